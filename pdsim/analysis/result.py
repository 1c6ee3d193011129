"""What one run's analysis reports (``result.json``): the fields, and reading them back checked.

Kept apart from the analysis itself so that reading a finished run's record (campaign status,
tables, the report) needs neither numpy's numerics nor scipy.
"""

from __future__ import annotations

import functools
import math
import typing
from dataclasses import MISSING, asdict, dataclass, field


@dataclass(frozen=True)
class Result:
    """Everything ``pdsim run --json`` reports for one run (SI units, ``_g`` in g)."""

    confinement: str
    drive: str
    engine: str
    frequency_hz: float
    amplitude_m: float
    target_accel_g: float
    measured_accel_g: float
    """A_gamma/g of the fundamental of gamma over the analysed periods (Eq. 10)."""
    particles: int
    mp_kg: float
    m_kg: float
    m_err_kg: float
    m_over_mp: float
    m_over_mp_err: float
    eta: float
    eta_err: float
    eta_over_mass_ratio: float
    eta_over_mass_ratio_err: float
    n_periods: int
    transient_periods: int
    blocks: int
    steps: int
    dt_s: float
    wall_s: float
    workdir: str
    mean_z_m: float
    static_z_m: float
    """-(M + m_p) g / K: the mean position the momentum balance demands."""
    mean_fp_N: float
    weight_N: float
    """-m_p g: the mean force of the spheres on the box when none leaves it."""
    impulse_quarters_N_s: list = field(default_factory=list)
    """Impulse of F_p per period in the box-motion quarters (1)-(4) of Fig. 3(a)."""
    impulse_fraction_12: float = float("nan")
    """Share of the impulse in quarters (1)+(2) (Fig. 3b)."""
    ibbm_eta_over_mass_ratio: float = float("nan")
    """Eq. (12) at the measured A_gamma/g."""
    valid: bool = True
    invalid_reason: str = ""
    measured_accel_g_err: float = float("nan")
    """Its correlation-aware standard error (as for m and eta)."""
    m_err_blocks_kg: float = float("nan")
    """The standard error over ``blocks`` blocks of periods, as pdsim reported before the
    correlation-aware error (kept for comparison: it undercounts correlated blocks)."""
    eta_err_blocks: float = float("nan")
    g_m: float = float("nan")
    """Statistical inefficiency of m's per-period influence series (1: independent periods)."""
    g_eta: float = float("nan")
    n_eff_m: float = float("nan")
    """Effectively independent periods behind m: n_periods / g_m."""
    n_eff_eta: float = float("nan")
    equilibration_period: int = -1
    """First period of the steady state detected in the whole drive (m, eta and the envelope of A_gamma,
    the latest)."""
    envelope_drift_g: float = float("nan")
    """Change of the per-period amplitude A_gamma/g along a straight line over the analysed periods."""
    envelope_drift_err_g: float = float("nan")
    """Its error (correlation-aware); a drift beyond three of them leaves the run not ``converged``."""
    converged: bool = False
    """n_eff of m and eta at least statistics.N_EFF_MIN, the detected steady state starts within the
    discarded transient, and the envelope of A_gamma does not drift."""
    convergence_note: str = ""
    stop_reason: str = ""
    """Why a ``target_error`` run ended (:mod:`pdsim.analysis.adaptive`); empty for a fixed-length run."""
    lid_gap_at_start_m: float = float("nan")
    """A closed box's gap between the bed's top and the lid at the drive's start (nan: open box)."""
    energy_in_J: float = float("nan")
    """The box's work on the spheres over the analysed periods, J (:mod:`pdsim.analysis.energy`; the native
    engine's: LIGGGHTS reports no dissipation, nan)."""
    energy_dissipated_J: float = float("nan")
    """What the contacts' damping and friction (Eqs. 6-7) dissipated over the analysed periods, J."""
    energy_residual: float = float("nan")
    """(work - dissipated - change of the spheres' kinetic and potential energy) / work."""
    eta_from_energy: float = float("nan")
    """eta from the dissipated energy per cycle, on Eq. (8)'s definition (docs/model.md)."""
    settle_time_s: float = float("nan")
    """How long the bed settled before the drive (``settle_s``, or where ``auto`` found it settled), s."""
    settle_ke_over_pe: float = float("nan")
    """The bed's kinetic over potential energy at the drive's start (:mod:`pdsim.model.settling`; nan: not
    measured, a run made before pdsim measured it or with ``settle_s = 0``)."""
    settle_weight_carried: float = float("nan")
    """The share of the bed's weight the box carried over the last window of settling (1: all)."""
    force_amplitude_N: float = float("nan")
    """F of a force-driven primary (``primary.excitation = "force"``), N; nan: driven through its base."""
    receptance_m_N: float = float("nan")
    """|Z_1| / F of a force-driven run: the fundamental of the box's displacement over the force, m/N
    (Z_1 = -Gamma / w^2, Eq. 10), beside A_gamma."""
    receptance_phase_rad: float = float("nan")
    """phi_z of that displacement against the force F cos(w t), rad (in (-pi, 0] below a resonance)."""

    def to_dict(self) -> dict:
        out = asdict(self)
        for key, value in out.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Result":
        """A result read back, checked for shape and type: a damaged record raises ValueError.

        Numbers may be null (NaN in the file's JSON); every field of the result must be there.
        """
        if not isinstance(data, dict):
            raise ValueError(f"a result must be a JSON object, got {type(data).__name__}")
        hints = _field_types(cls)
        values = {}
        for name, f in cls.__dataclass_fields__.items():
            if name not in data:
                if f.default is not MISSING or f.default_factory is not MISSING:
                    continue
                raise ValueError(f"the result has no {name!r}")
            values[name] = _checked(name, hints[name], data[name])
        return cls(**values)


@functools.lru_cache(maxsize=None)
def _field_types(cls) -> dict:
    """The fields' types, once per class: resolving them took 1.7 ms a result, most of reading back
    the 3,205 runs of the paper's bundle."""
    return typing.get_type_hints(cls)


def _checked(name: str, hint, value):
    """``value`` as the type ``hint`` of a result field, or ValueError naming the field."""
    if hint is float:
        if value is None:
            return float("nan")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is bool or hint is str:
        if isinstance(value, hint):
            return value
    elif typing.get_origin(hint) is list or hint is list:
        if isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return [float(v) for v in value]
    raise ValueError(f"the result's {name!r} is {value!r}, not a {getattr(hint, '__name__', hint)}")
