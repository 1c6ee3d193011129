"""Regenerate the small campaign tables and run directories that tests/studies/test_paper.py reads.

    .venv/bin/python tests/data/paper/make_fixture.py

Two tiny native campaigns (strict 1D at 160 Hz, coupled and kinematic, two seeds; quasi-1D at 8 Hz
at Fig. 5's accelerations; quasi-1D at 3.4 g at 10, 40 and 160 Hz), collected, then copied here with only the files the report reads. The
tests read the tables, not the campaign files, so the copies stay readable when a later kernel
change re-keys runs.
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _campaign(description: str, base: str, sweep: str) -> str:
    """A tiny native campaign: 40 samples per period, a few periods."""
    return (f'description = "test fixture: {description}"\noutput = "out"\n[base]\nengine = "native"\n'
            f"samples_per_period = 40\n{base}\n[sweep]\n{sweep}\n")


CAMPAIGNS = {
    "tiny_160": _campaign("strict 1D at 160 Hz",
                          'confinement = "1d"\nfrequency_hz = 160\ntransient = 2\nperiods = 10',
                          'accel_g = [2.0, 6.0, 12.0]\ndrive = ["coupled", "kinematic"]\nseeds = 2'),
    "tiny_8": _campaign("quasi-1D at 8 Hz", 'confinement = "q1d"\nfrequency_hz = 8\ntransient = 1\nperiods = 5',
                        "accel_g = [4.61, 6.99, 7.56, 9.66, 10.78]"),
    "tiny_fr": _campaign("a frequency response of quasi-1D at 3.4 g",
                         'confinement = "q1d"\naccel_g = 3.4\ntransient = 2\nperiods = 4',
                         "frequency_hz = [10, 40, 160]"),
}
KEEP = ("config.json", "result.json", "provenance.json", "timeseries.npz")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, text in CAMPAIGNS.items():
            path = tmp / f"{name}.toml"
            path.write_text(text)
            for command in ("run", "collect"):
                subprocess.run([sys.executable, "-m", "pdsim.cli", "-q", "campaign", command, str(path)], check=True)
            shutil.copy(tmp / "out" / f"{name}.csv", HERE / f"{name}.csv")
        shutil.rmtree(HERE / "runs", ignore_errors=True)
        for run in (tmp / "out" / "runs").iterdir():
            (HERE / "runs" / run.name).mkdir(parents=True)
            for file in KEEP:
                shutil.copy(run / file, HERE / "runs" / run.name / file)
    return 0


if __name__ == "__main__":
    sys.exit(main())
