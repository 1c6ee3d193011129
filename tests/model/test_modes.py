"""The structure of several modes (pdsim.model.modes): one mode is the paper's primary, two modes are a
two-mass chain solved directly, and a mode that cannot carry a damper is refused, its field named."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from pdsim.design.response import amplitude
from pdsim.errors import ConfigError
from pdsim.model import modes
from pdsim.model.primary import PrimarySystem


@pytest.mark.parametrize("load", [0.0, 0.05, complex(0.04, -0.02)])
@pytest.mark.parametrize("frequency_hz", [5.0, 15.0, 40.0])
def test_one_mode_is_the_papers_primary(load, frequency_hz):
    primary = PrimarySystem()
    mode = modes.of_primary(primary)
    w = 2 * math.pi * frequency_hz
    base = modes.point_response([mode], w, load, base_amplitude_m=2e-4)
    assert base == pytest.approx(amplitude(primary, w, load, 2e-4, "base"), rel=1e-12)
    force = modes.point_response([mode], w, load, force_N=0.5)
    assert force == pytest.approx(amplitude(primary, w, load, 0.5, "force"), rel=1e-12)


def _chain():
    """Two masses on springs in a chain from the ground, damping proportional to stiffness (so that the
    undamped modes diagonalise it), the damper on the second mass."""
    m = np.diag([3.0, 1.2])
    k1, k2, alpha = 40000.0, 15000.0, 2e-4
    k = np.array([[k1 + k2, -k2], [-k2, k2]])
    return m, k, alpha * k, k1, alpha * k1


def _chain_modes():
    m, k, c, _, _ = _chain()
    w2, vectors = scipy.linalg.eigh(k, m)  # mass-normalised: vectors^T m vectors = 1
    w = np.sqrt(w2)
    alpha = c[0, 0] / k[0, 0]
    return [modes.Mode(frequency_hz=wi / (2 * math.pi), damping_ratio=alpha * wi / 2, shape=vectors[1, i],
                       participation=float(vectors[:, i] @ m @ np.ones(2))) for i, wi in enumerate(w)], vectors


@pytest.mark.parametrize("frequency_hz", [8.0, 14.0, 20.0, 31.0, 45.0])
def test_two_modes_are_the_two_mass_chain_solved_directly(frequency_hz):
    m, k, c, k1, c1 = _chain()
    found, vectors = _chain_modes()
    load = complex(0.1, -0.03)
    w = 2 * math.pi * frequency_hz
    dynamic = k + 1j * w * c - w**2 * m - w**2 * load * np.diag([0.0, 1.0])
    base = np.linalg.solve(dynamic, np.array([k1 + 1j * w * c1, 0.0]) * 1e-4)
    assert modes.point_response(found, w, load, base_amplitude_m=1e-4) == pytest.approx(base[1], rel=1e-10)
    # a force on the first mass, its shapes there
    force = np.linalg.solve(dynamic, np.array([2.0, 0.0]))
    assert modes.point_response(found, w, load, force_N=2.0, force_shapes=vectors[0]) == \
        pytest.approx(force[1], rel=1e-10)


@pytest.mark.parametrize("field, value, words", [
    ("frequency_hz", 0.0, "must be > 0"), ("frequency_hz", -3.0, "must be > 0"),
    ("damping_ratio", 1.0, "must be < 1"), ("damping_ratio", -0.1, "must be >= 0"),
    ("shape", 0.0, "must not be 0"),
])
def test_a_mode_that_cannot_be_is_refused_naming_its_field(field, value, words):
    fields = {"frequency_hz": 15.0, "damping_ratio": 0.01, "shape": 0.6, "participation": 1.5, field: value}
    with pytest.raises(ConfigError) as err:
        modes.Mode(**fields)
    assert err.value.parameter == field and words in str(err.value)


def test_a_force_needs_one_shape_per_mode_and_one_excitation_at_a_time():
    found, _ = _chain_modes()
    with pytest.raises(ValueError, match="one per mode"):
        modes.point_response(found, 100.0, force_N=1.0, force_shapes=[1.0])
    with pytest.raises(ValueError, match="either"):
        modes.point_response(found, 100.0, base_amplitude_m=1e-4, force_N=1.0)
