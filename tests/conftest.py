"""Shared test helpers (small configurations, the real-binary skip) and the tiers' guard.

The tiers: a test marked ``engine`` (or ``liggghts``) launches an engine and is also ``slow``; a test marked
``slurm`` starts or uses a one-node Slurm (:func:`slurm_cluster`) and is also ``slow``; a test marked
``slow`` takes more than about a second for another reason. ``./run test-fast`` runs ``-m "not slow"``,
``./run test`` everything. A test not marked ``engine`` that launches one fails (tests/engine_guard.py).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

from pdsim.model.config import RunConfig
from tests import engine_guard
from tests.paths import ROOT

# the fuzz tests draw the same examples on every machine, keep no example database in the clone, and
# are never failed for a slow example (the machines are shared)
settings.register_profile("pdsim", database=None, derandomize=True, deadline=None, print_blob=True)
settings.load_profile("pdsim")

HAVE_LIGGGHTS = shutil.which("liggghts") is not None

needs_liggghts = pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")


def small_config(**changes) -> RunConfig:
    """A q1d run short enough for a unit or parser test."""
    base = dict(
        confinement="q1d",
        frequency_hz=160.0,
        accel_g=3.0,
        periods=4,
        transient=1,
        blocks=2,
        samples_per_period=50,
        settle_s=0.002,
        settle_check=False,  # 2 ms: the bed has not settled, on purpose (short)
    )
    base.update(changes)
    return RunConfig(**base)


@pytest.fixture(scope="session")
def regenerated_report(tmp_path_factory):
    """The report regenerated from the shipped results bundle, once per session: (its directory, seconds)."""
    import time

    from pdsim.cli.main import main

    bundle = ROOT / "docs" / "results" / "bundle"
    out = tmp_path_factory.mktemp("report")
    start = time.monotonic()
    assert main(["report", "--from", str(bundle), "--out", str(out), "--overwrite", "--pdf"]) == 0
    return out, time.monotonic() - start


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    """A real one-node Slurm (tests/slurm_cluster.py) for the session, ``SLURM_CONF`` set in ``os.environ``
    while it lives (restored after), so that ``sbatch`` and pdsim's Slurm code reach it. Skips, saying
    why, where Slurm or MUNGE is not installed; fails, with the daemon's last lines, where they are but
    the cluster does not start. Mark the tests that use it ``@pytest.mark.slurm``."""
    from tests.slurm_cluster import ClusterError, one_node_slurm, unavailable

    if (reason := unavailable()) is not None:
        pytest.skip(reason)
    with contextlib.ExitStack() as stack:
        try:
            cluster = stack.enter_context(one_node_slurm(tmp_path_factory.mktemp("slurm")))
        except ClusterError as error:
            pytest.fail(f"the one-node Slurm did not start: {error}", pytrace=False)
        environ = stack.enter_context(pytest.MonkeyPatch.context())
        for key, value in cluster.env.items():
            environ.setenv(key, value)
        yield cluster


def dumped_atoms(run_dir) -> list[list[str]]:
    """Every atom row (its fields as text: id type x y z vx vy vz radius) of every frame of ``run_dir``'s
    particle output (``dump/particles.dump``)."""
    rows, atoms = [], False
    for line in (run_dir / "dump" / "particles.dump").read_text().splitlines():
        if line.startswith("ITEM:"):
            atoms = line.startswith("ITEM: ATOMS")
            continue
        if atoms:
            rows.append(line.split())
    return rows


# --- the tiers' guard ----------------------------------------------------------------------------------

MAY_LAUNCH = ("engine", "liggghts")
"""The markers of a test that may launch an engine."""
SLOW_BY_MARK = (*MAY_LAUNCH, "slurm")
"""The markers that make a test slow by themselves (an engine's run, a Slurm cluster's start and jobs)."""
_guard_dir: Path | None = None
_guard_count = 0
_watch = pytest.StashKey[tuple]()


def _forbid(name: str) -> tuple:
    """Refuse launches in this process and its Python children, reporting to a new file ``name``; returns
    what :func:`_allow` restores."""
    global _guard_count
    _guard_count += 1
    safe = re.sub(r"[^\w.-]", "_", name)[:80]
    report = _guard_dir / f"{_guard_count:05d}-{safe}.txt"
    saved = {key: os.environ.get(key) for key in (engine_guard.REPORT_ENV, "PYTHONPATH")}
    os.environ.update(engine_guard.child_environment(str(report)))
    engine_guard.forbid(str(report))
    return report, saved


def _allow(watch: tuple) -> None:
    engine_guard.forbid(None)
    for key, value in watch[1].items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


def _launches(report: Path) -> str:
    """What ``report`` says was launched, one line each, naming the process; empty if nothing."""
    return "".join(f"  {what} ({'in the test process' if pid == os.getpid() else f'in process {pid}, a child'})\n"
                   for pid, what in engine_guard.launches(str(report)))


def _xdist_controller(config) -> bool:
    """Whether this process is pytest-xdist's controller (``-n 2``): it runs no test and collects none, and
    its workers, each a pytest process guarding itself, must not inherit a guarded environment."""
    return (not hasattr(config, "workerinput") and getattr(config.option, "dist", "no") != "no"
            and bool(getattr(config.option, "tx", None)) and not config.getoption("collectonly"))


def pytest_configure(config):
    global _guard_dir
    if _xdist_controller(config):
        return
    engine_guard.install()
    _guard_dir = Path(tempfile.mkdtemp(prefix="pdsim-engine-guard-"))
    config.stash[_watch] = _forbid("collection")  # nothing may launch while the tests are collected


def pytest_unconfigure(config):
    if _watch in config.stash:
        _allow(config.stash[_watch])
    if _guard_dir is not None:
        shutil.rmtree(_guard_dir, ignore_errors=True)


def pytest_collection_finish(session):
    watch = session.config.stash[_watch]
    _allow(watch)
    if launched := _launches(watch[0]):
        raise pytest.UsageError(f"collecting the tests launched an engine:\n{launched}")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items):
    # before -m deselects: an engine test, a Slurm test, is a slow test
    for item in items:
        if "slurm_cluster" in getattr(item, "fixturenames", ()):  # a test that forgot its mark still waits
            item.add_marker(pytest.mark.slurm)                     # for the cluster: never in the fast tier
        if any(item.get_closest_marker(m) for m in SLOW_BY_MARK):
            item.add_marker(pytest.mark.slow)
        if (group := _shared_setup(item)) is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))


def _shared_setup(item) -> str | None:
    """The group of the tests that share ``item``'s expensive setup, a fixture of the tests' own of session,
    module or class scope (a campaign run once for a module's tests, the report regenerated once): under
    pytest-xdist (``./run test``, ``--dist loadgroup``) one worker runs them all and builds it once, where
    two would each build it. None if it has none."""
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    ours = [d[-1] for d in defs.values() if d and d[-1].baseid]  # plugins' and pytest's own have none
    if session := sorted(d.argname for d in ours if d.scope == "session"):
        return session[0]
    if any(d.scope in ("module", "class", "package") for d in ours):
        return item.nodeid.split("::")[0]
    return None


def _launched(item) -> str | None:
    """Why ``item`` fails for launching an engine, once; None if it launched none (or may)."""
    watch = item.stash.get(_watch, None)
    if watch is None or not (launched := _launches(watch[0])):
        return None
    watch[0].unlink()
    return (f"{item.nodeid} is not marked engine but launched one:\n{launched}"
            "mark it @pytest.mark.engine (it then runs in ./run test only)")


def _phase(item):
    """Run one phase of ``item`` (the wrapped hook); fail it if it launched an engine, also when it raised."""
    try:
        result = yield
    except BaseException:
        if why := _launched(item):
            raise pytest.fail.Exception(why, pytrace=False) from None
        raise
    if why := _launched(item):
        pytest.fail(why, pytrace=False)
    return result


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    if not any(item.get_closest_marker(m) for m in MAY_LAUNCH):
        item.stash[_watch] = _forbid(item.name)
    return (yield from _phase(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    return (yield from _phase(item))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item, nextitem):
    try:
        return (yield from _phase(item))
    finally:
        if (watch := item.stash.get(_watch, None)) is not None:
            _allow(watch)
