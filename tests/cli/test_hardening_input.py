"""Hostile input is refused with a message, never a traceback: TOML nested thousands deep (D4), a
10 MB value (D15), a bed bigger than the address-space limit (D7)."""

from __future__ import annotations

import pytest

from campaign_util import cli

DEEP = "v = " + "[" * 4000 + "]" * 4000 + "\n"
REQUIRED = ["run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--engine", "native",
            "--periods", "2", "--transient", "0"]


def _pdsim(args, cwd, preexec_fn=None):
    return cli(*args, cwd=cwd, preexec_fn=preexec_fn)


@pytest.mark.parametrize("where", ["config", "campaign", "set"])
def test_toml_nested_thousands_deep_is_bad_input_naming_where(tmp_path, where):
    if where == "config":
        (tmp_path / "deep.toml").write_text(DEEP.replace("v = ", "box_m = "))
        out = _pdsim([*REQUIRED, "--config", "deep.toml", "--workdir", "w"], tmp_path)
        named = "deep.toml"
    elif where == "campaign":
        (tmp_path / "deep.toml").write_text('[base]\nconfinement = "q1d"\n' + DEEP)
        out = _pdsim(["campaign", "status", "deep.toml"], tmp_path)
        named = "deep.toml"
    else:
        out = _pdsim([*REQUIRED, "--set", "box_m=" + "[" * 4000 + "]" * 4000, "--workdir", "w"], tmp_path)
        named = "--set box_m"
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and "RecursionError" not in out.stderr
    assert named in out.stderr and "nested too deeply" in out.stderr
    assert not (tmp_path / "w").exists()


@pytest.mark.slow
def test_a_huge_value_is_quoted_short(tmp_path):
    (tmp_path / "big.toml").write_text('confinement = "' + "x" * 10_000_000 + '"\n')
    out = _pdsim(["run", "--frequency", "160", "--accel", "3", "--config", "big.toml", "--workdir", "w"], tmp_path)
    assert out.returncode == 2
    assert "confinement" in out.stderr and len(out.stderr) < 3000, len(out.stderr)
    assert "more characters" in out.stderr


def test_a_bed_beyond_the_address_space_limit_is_refused_before_it_starts(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))

    out = _pdsim([*REQUIRED[:-4], "--particles", "3000000", "--box", "0.5", "0.5", "--periods", "2",
                  "--transient", "0", "--workdir", "w"], tmp_path, preexec_fn=limit)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and "address-space limit" in out.stderr and "--particles" in out.stderr
    assert not (tmp_path / "w").exists()


def test_too_little_address_space_to_load_the_libraries_is_a_message(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (300 * 2**20, 300 * 2**20))

    out = _pdsim([*REQUIRED, "--workdir", "w"], tmp_path, preexec_fn=limit)
    if out.returncode == 0:
        pytest.skip("300 MiB of address space is enough on this machine")
    assert out.returncode == 7, out.stderr
    assert "Traceback" not in out.stderr and "ulimit -v" in out.stderr
