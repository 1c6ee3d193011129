"""LIGGGHTS under MPI (``mpirun -np 2`` as the launcher): the coupled deck gives the serial result.

The domain is cut in x (``processors * * 1``), so both processes hold spheres and the coupling's
forces and the proxy's position cross processes every step.
"""

import shutil

import numpy as np
import pytest

from pdsim import engines
from pdsim.errors import EngineNotFound
from pdsim.run import simulate
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import TimeSeries
from tests.conftest import needs_liggghts, small_config

pytestmark = [needs_liggghts, pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun (openmpi-bin) not installed")]


def test_two_processes_give_the_serial_result(tmp_path):
    config = small_config(confinement="3d", particles=60, periods=10, transient=2, samples_per_period=50,
                          settle_s=0.01, settle_check=False)
    serial = simulate(config, tmp_path / "serial", engine=engines.get("liggghts", launcher=""))
    parallel = simulate(config, tmp_path / "np2", engine=engines.get("liggghts", launcher="mpirun -np 2"))
    stdout = (tmp_path / "np2" / "stdout.txt").read_text()
    assert "2 by 1 by 1 MPI processor grid" in stdout
    assert "on 2 procs" in stdout
    for name in ("m_over_mp", "eta_over_mass_ratio", "measured_accel_g"):
        a, b = getattr(serial, name), getattr(parallel, name)
        sigma = np.hypot(getattr(serial, name + "_err"), getattr(parallel, name + "_err"))
        assert abs(a - b) <= 3 * sigma, (name, a, b, sigma)
    # the sums differ at most in their order, so the runs start out the same
    z = [TimeSeries.load(RunDir(tmp_path / k).timeseries).column("z_m")[:50] for k in ("serial", "np2")]
    np.testing.assert_allclose(z[1], z[0], rtol=1e-9)


def test_a_missing_launcher_is_named_before_launching(tmp_path):
    engine = engines.get("liggghts", launcher="no-such-mpirun -np 2")
    with pytest.raises(EngineNotFound, match="no-such-mpirun"):
        engine.check()
