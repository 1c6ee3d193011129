"""A structure of several modes in the standard modal form, and its steady response with a damper.

With mass-normalised modes (shape phi_i at the damper's point along the drive axis, 1/sqrt(kg)) and
participation factors Gamma_i = phi_i^T M 1 (sqrt(kg)), a base motion u_b(t) gives for each mode

    q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = -Gamma_i u_b'' + phi_i F_d,

and the damper's point moves by sum_i phi_i q_i relative to the base; a force F at a point of shape psi_i
enters as psi_i F. One mode with phi = 1/sqrt(M), Gamma = sqrt(M), w^2 = K/M and 2 zeta w = C/M is the
paper's primary of Eqs. (1)-(2) exactly (:func:`of_primary`).

A damper of complex apparent mass m~ at the point adds F_d = -m~ x_d'' (x_d its absolute motion). In the
steady state at w, with D_i = w_i^2 - w^2 + 2 i zeta_i w_i w, the modes solve
(D - m~ w^2 phi phi^T) q = r, a diagonal plus a rank-one matrix, whose solution along phi is

    phi^T q = (phi^T D^-1 r) / (1 - m~ w^2 phi^T D^-1 phi)        (Sherman-Morrison),

with r = w^2 U (Gamma + m~ phi) for the base amplitude U (the point then moves by U + phi^T q) and
r = psi F for a force F. For one mode this is the primary's Z = (K + i w C) U / (K - (M + m~) w^2 + i w C)
and Z = F / (K - (M + m~) w^2 + i w C).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pdsim.errors import ConfigError
from pdsim.model.mode import Mode
from pdsim.model.primary import GRAVITY_M_S2


def of_primary(primary) -> Mode:
    """The paper's primary (a :class:`~pdsim.model.primary.PrimarySystem`) as its one mode:
    phi = 1/sqrt(M), Gamma = sqrt(M), f = sqrt(K/M)/2pi, zeta = C/(2 sqrt(K M))."""
    m, k, c = primary.mass_kg, primary.stiffness_N_m, primary.damping_N_s_m
    return Mode(frequency_hz=math.sqrt(k / m) / (2.0 * math.pi), damping_ratio=c / (2.0 * math.sqrt(k * m)),
                shape=1.0 / math.sqrt(m), participation=math.sqrt(m))


class _Arrays(NamedTuple):
    w: np.ndarray
    zeta: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray


def _arrays(modes) -> _Arrays:
    return _Arrays(np.array([mode.omega_rad_s for mode in modes]), np.array([mode.damping_ratio for mode in modes]),
                   np.array([mode.shape for mode in modes]), np.array([mode.participation for mode in modes]))


def _force_shapes(phi: np.ndarray, force_shapes) -> np.ndarray:
    """psi: the modes' shapes where a force acts, one per mode (None: at the damper's point, phi)."""
    if force_shapes is None:
        return phi
    psi = np.asarray(force_shapes, dtype=float)
    if psi.shape != phi.shape:
        raise ConfigError("force_shapes", f"one per mode ({len(phi)}), got {psi.size}")
    return psi


def _respond(a: _Arrays, omega_rad_s, load, base_amplitude_m: float | None, force_N: float | None,
             psi: np.ndarray):
    # the modes along a last axis; the frequency and the load (numbers or arrays) broadcast together
    w = np.asarray(omega_rad_s, dtype=float)
    load = np.asarray(load)
    shape = np.broadcast_shapes(w.shape, load.shape)
    diagonal = a.w**2 - w[..., None] ** 2 + 2j * a.zeta * a.w * w[..., None]
    along_phi = np.sum(a.phi**2 / diagonal, axis=-1)
    if base_amplitude_m is not None:
        driven = w**2 * base_amplitude_m * (np.sum(a.phi * a.gamma / diagonal, axis=-1) + load * along_phi)
    else:
        driven = np.broadcast_to(force_N * np.sum(a.phi * psi / diagonal, axis=-1), shape)
    motion = driven / (1.0 - load * w**2 * along_phi)
    if base_amplitude_m is not None:
        motion = motion + base_amplitude_m
    return complex(motion) if np.ndim(motion) == 0 else motion


def point_response(modes, omega_rad_s: float, load=0.0, base_amplitude_m: float | None = None,
                   force_N: float | None = None, force_shapes=None):
    """Complex amplitude of the damper's point's absolute motion (e^{i w t}), m, at ``omega_rad_s``, with a
    load of complex apparent mass ``load`` (kg, a number or an array of them; 0: none) there. Give the base
    amplitude U (m), or a force F (N) acting where the modes' shapes are ``force_shapes`` (1/sqrt(kg), one
    per mode; None: at the damper's point)."""
    if (base_amplitude_m is None) == (force_N is None):
        raise ValueError("give either base_amplitude_m or force_N")
    a = _arrays(modes)
    return _respond(a, omega_rad_s, load, base_amplitude_m, force_N, _force_shapes(a.phi, force_shapes))


@dataclass(frozen=True)
class Structure:
    """A structure of several modes carrying a damper at the point its shapes are given for: what the design
    path's harmonic balance drives in place of the paper's primary (:mod:`pdsim.design.response`)."""

    modes: tuple[Mode, ...]
    gravity_m_s2: float = GRAVITY_M_S2
    force_shapes: tuple[float, ...] | None = None
    """The modes' shapes where a force acts (1/sqrt(kg)); None: at the damper's point."""
    _arrays: _Arrays = field(init=False, repr=False, compare=False)
    _psi: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not self.modes:
            raise ConfigError("modes", "a structure needs at least one mode")
        # built once: the harmonic balance asks for the response thousands of times
        arrays = _arrays(self.modes)
        object.__setattr__(self, "_arrays", arrays)
        object.__setattr__(self, "_psi", _force_shapes(arrays.phi, self.force_shapes))

    def response(self, omega_rad_s: float, load, level: float, excitation: str):
        """Z of the damper's point carrying ``load`` under a base amplitude (``excitation`` "base", ``level``
        in m) or a force (``"force"``, N)."""
        if excitation == "base":
            return _respond(self._arrays, omega_rad_s, load, level, None, self._psi)
        return _respond(self._arrays, omega_rad_s, load, None, level, self._psi)

    @property
    def label(self) -> str:
        return f"{len(self.modes)} modes, " + ", ".join(f"{m.frequency_hz:.4g}" for m in self.modes) + " Hz"


class Start(NamedTuple):
    """The modes' state at t = 0 of the rigidly loaded steady state (:func:`rigid_start`): each mode's
    coordinate and velocity (sqrt(kg) m, sqrt(kg) m/s), and the damper's point's absolute position and
    velocity along the drive axis (m, m/s)."""

    q: np.ndarray
    qdot: np.ndarray
    point_m: float
    point_m_s: float


def rigid_start(modes, omega_rad_s: float, load_kg: float, level: float, excitation: str,
                gravity_m_s2: float) -> Start:
    """The steady state at t = 0 under u_b = U cos(w t) (``excitation`` "base", ``level`` U in m) or a force
    F cos(w t) (``"force"``, F in N, entering mode i as participation_i F) with a rigid load ``load_kg`` at
    the point: what a run starts from, so that its transient is short. ``gravity_m_s2`` is g along the drive
    axis (0 sideways): a base-excited structure's own weight loads mode i with -Gamma_i g, the load's weight
    with -phi_i m g (of a force-excited one only the load's: its participations are the force's shapes).

    The modes solve (D - m w^2 phi phi^T) q = r with r = w^2 U (Gamma + m phi) (base) or psi F (force);
    along phi, s = phi^T D^-1 r / (1 - m w^2 phi^T D^-1 phi) (Sherman-Morrison), and q = D^-1 (r + m w^2 s phi).
    """
    a = _arrays(modes)
    w = omega_rad_s
    diagonal = a.w**2 - w**2 + 2j * a.zeta * a.w * w
    if excitation == "base":
        r = w**2 * level * (a.gamma + load_kg * a.phi)
        static = -(a.gamma + load_kg * a.phi) * gravity_m_s2 / a.w**2
    else:
        r = a.gamma * level + 0j
        static = -load_kg * a.phi * gravity_m_s2 / a.w**2
    along = np.sum(a.phi * r / diagonal) / (1.0 - load_kg * w**2 * np.sum(a.phi**2 / diagonal))
    amplitude = (r + load_kg * w**2 * along * a.phi) / diagonal
    q = static + amplitude.real
    qdot = (1j * w * amplitude).real
    base = level if excitation == "base" else 0.0
    return Start(q, qdot, float(base + np.dot(a.phi, q)), float(np.dot(a.phi, qdot)))
