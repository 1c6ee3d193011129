"""The front door answers at once: building the parser imports none of the heavy libraries, and the
names the command line keeps for itself (so as not to import them) are those of the code behind."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("matplotlib", "scipy", "pandas", "numba", "pymbar", "dask", "distributed", "meshio", "pyarrow")

PROBE = """
import sys
from pdsim.cli.main import build_parser
argv = sys.argv[1:]
try:
    build_parser(argv).parse_args(argv)
except SystemExit:
    pass
heavy = sorted({name.split(".")[0] for name in sys.modules} & set(%r))
print("HEAVY", " ".join(heavy))
""" % (HEAVY,)


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["campaign", "--help"], ["campaign", "run", "--help"],
                                  ["crossval", "--help"], ["report", "--help"], ["figure", "--help"],
                                  ["animate", "--help"], ["--version"]])
def test_building_the_parser_imports_no_heavy_library(argv):
    out = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("HEAVY")][-1]
    assert line.split() == ["HEAVY"], f"pdsim {' '.join(argv)} imported {line[6:]}"


def test_the_top_level_help_imports_no_command_and_not_even_pydantic():
    probe = PROBE.replace("print(\"HEAVY\"", "print(\"MODULES\", 'pydantic' in sys.modules, "
                          "sorted(m for m in sys.modules if m.startswith('pdsim.cli.') and m not in "
                          "('pdsim.cli.main', 'pdsim.cli.common')))\nprint(\"HEAVY\"")
    out = subprocess.run([sys.executable, "-c", probe, "--help"], capture_output=True, text=True, timeout=60)
    assert "MODULES False []" in out.stdout, out.stdout


def test_version():
    from pdsim import __version__

    out = subprocess.run([sys.executable, "-m", "pdsim.cli", "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == f"pdsim {__version__}"


def test_every_command_of_the_table_builds_and_has_its_help():
    from pdsim.cli.main import COMMANDS, HELPS, build_parser

    parser = build_parser()  # every command in full
    assert {name for name, *_ in COMMANDS} == set(HELPS)
    for name, *_ in COMMANDS:
        with pytest.raises(SystemExit) as stop:
            parser.parse_args([name, "--help"])
        assert stop.value.code == 0


def test_the_names_the_command_line_keeps_are_those_of_the_code():
    from pdsim.campaign import record, runner
    from pdsim.cli import campaign
    from pdsim.studies.paper import FIGURE_NAMES, gallery

    assert FIGURE_NAMES == tuple(sorted(gallery.FIGURES))
    assert campaign.EXECUTORS == runner.EXECUTORS
    assert (campaign.COMPLETE, campaign.DAMAGED, campaign.FAILED, campaign.PENDING, campaign.RUNNING) == \
        (record.COMPLETE, record.DAMAGED, record.FAILED, record.PENDING, record.RUNNING)


@pytest.mark.engine
def test_json_goes_alone_to_stdout_and_the_summary_to_stderr(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pdsim.cli", "run", "--confinement", "q1d", "--frequency", "160",
                          "--accel", "3", "--periods", "2", "--transient", "0", "--samples-per-period", "50",
                          "--settle", "0.002", "--set", "settle_check=false", "--engine", "native", "--workdir", str(tmp_path / "r"), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["engine"] == "native"  # what `| python -m json.tool` reads
    assert "m/m_p" in out.stderr
