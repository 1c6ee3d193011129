"""``pdsim animate``: a GIF from a tiny run with particle output, and clear refusals."""

import pytest
from PIL import Image

from pdsim.studies.animate import animate
from pdsim.cli.main import main
from pdsim.run import simulate
from tests.conftest import small_config


@pytest.fixture(scope="module")
def dumped(tmp_path_factory):
    path = tmp_path_factory.mktemp("run")
    simulate(small_config(engine="native", periods=2, transient=0, samples_per_period=20), path, dump_every=2)
    return path


@pytest.mark.engine
def test_gif_of_the_last_period(dumped, tmp_path):
    out = animate(dumped, tmp_path / "bed.gif", periods=1.0, fps=10)
    with Image.open(out) as gif:
        assert gif.n_frames == 10  # one period of 20 samples, a frame every 2
        assert gif.size[0] > 300 and gif.size[1] > 300


@pytest.mark.engine
def test_command_writes_the_animation(dumped, tmp_path, capsys):
    assert main(["animate", str(dumped), "--out", str(tmp_path / "a.gif"), "--periods", "0.5"]) == 0
    assert (tmp_path / "a.gif").stat().st_size > 1000
    assert "animate: 5 of 5 frames" in capsys.readouterr().err


@pytest.mark.engine
def test_run_without_particle_output_is_refused(tmp_path, capsys):
    simulate(small_config(engine="native", periods=2, transient=0, samples_per_period=20), tmp_path / "r")
    assert main(["animate", str(tmp_path / "r"), "--out", str(tmp_path / "a.gif")]) == 2
    assert "--dump-every" in capsys.readouterr().err


@pytest.mark.parametrize("name, reason", [("a.avi", "must end in"), ("a.gif", "RUNDIR")])
def test_bad_output_or_directory_exits_2(tmp_path, capsys, name, reason):
    assert main(["animate", str(tmp_path / "nothing"), "--out", str(tmp_path / name)]) == 2
    assert reason in capsys.readouterr().err


@pytest.mark.engine
def test_mp4_without_ffmpeg_says_so(dumped, tmp_path, capsys):
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is installed here")
    assert main(["animate", str(dumped), "--out", str(tmp_path / "a.mp4")]) == 2
    assert "ffmpeg" in capsys.readouterr().err
