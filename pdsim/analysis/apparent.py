"""From a time series to the apparent mass m and the loss factor eta (section 4).

m   = A_F / A_gamma - M                          Eq. (11)
eta = tan(phi_z - phi_F),  phi_z = phi_gamma + pi  Eq. (8)
with A_F e^{i phi_F} and A_gamma e^{i phi_gamma} the fundamentals of F(t)
(Eq. 2) and gamma(t) (Eq. 3) over the analysed whole periods, Eqs. (9)-(10).
The uncertainties are standard errors over blocks of consecutive periods.
Nothing here knows which engine produced the series.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pdsim.analysis import energy, fourier, ibbm, statistics, stopping
from pdsim.analysis.result import Result
from pdsim.model.config import RunConfig
from pdsim.errors import InvalidRun
from pdsim.rundir.timeseries import TimeSeries
from pdsim.model import drive, settling, timestep


@dataclass(frozen=True)
class Fundamentals:
    force: complex
    """Eq. (9) component of F."""
    accel: complex
    """Eq. (10) component of gamma."""

    def apparent_mass_kg(self, mass_kg: float) -> float:
        return abs(self.force) / abs(self.accel) - mass_kg

    @property
    def loss_factor(self) -> float:
        phi_z = np.angle(self.accel) + math.pi
        return math.tan(phi_z - np.angle(self.force))

    @property
    def displacement_phase(self) -> float:
        """phi_z of z_1(t) = A_z cos(w t + phi_z)."""
        return float(np.angle(self.accel) + math.pi)


ENVELOPE_DRIFT_SIGMAS = 3.0
"""A run's envelope drifts when its straight-line change over the analysed periods exceeds this many of its
errors (:func:`pdsim.analysis.statistics.drift`); such a run is valid but not ``converged``, and says so."""

START_SHIFT_SIGMAS = 1.0
"""A start of the steady state detected after the discarded transient counts (the run is not steady) when
dropping the periods before it would move the estimate by more than this many of the move's errors
(:func:`pdsim.analysis.statistics.start_shift`) and by more than :data:`START_SHIFT_FLOOR`, or when the
envelope drifts. One error: a move within it biases the run by less than the error it reports (the move's
error is at most the run's). At two, seeds whose m was still rising by 1.7-1.9 of their errors, all the
same way, were let through (tests/analysis/test_ensemble.py)."""

START_SHIFT_FLOOR = 1e-3
"""The smallest move of a late start that counts: of m in units of m_p, of eta, and of A_gamma relative
to itself. Well below what any run resolves (pooled errors of m/m_p are 0.002-0.02): on a rigid bed, whose
eta is 1e-5-1e-4, the detected start landed at period 25-48, moving eta by 2e-7-3e-5 -- many of its tiny
errors, and nothing a surface or a response can see (docs/statistics.md, "Steady state")."""


def analysed_indices(series: TimeSeries, transient: int, periods: int) -> slice:
    """Rows of the ``periods`` whole periods after the first ``transient`` periods.

    A window-mean row at t covers (t - dt_sample, t], so period j holds the rows
    with t in (j T, (j+1) T]. Samples are uniform and in time order, so the rows
    are one slice (indexing with it gives views, not copies).
    """
    s = series.samples_per_period
    t = series.column("t_s")
    first, last = transient * s + 1, (transient + periods) * s
    dt = series.sample_interval_s
    lo, hi = np.searchsorted(t, [(first - 0.5) * dt, (last + 0.5) * dt])
    if hi - lo != periods * s:
        raise InvalidRun(
            f"the time series holds {hi - lo} of the {periods * s} samples of periods "
            f"{transient}..{transient + periods}: too short for the analysis"
        )
    return slice(int(lo), int(hi))


def signal(series: TimeSeries, rows: slice, name: str) -> tuple[np.ndarray, np.ndarray, float | None]:
    """(values, times, window) of column ``name`` over ``rows``: the analysis window of a column is its
    sample interval where the engine recorded window means (F, gamma), else None (point samples)."""
    window = series.sample_interval_s if name in series.window_columns else None
    return series.column(name)[rows], series.column("t_s")[rows], window


def whole(F_all: np.ndarray, G_all: np.ndarray, config: RunConfig) -> Fundamentals:
    """The Eq. (9)-(10) fundamentals of F and gamma over the analysed periods: over whole periods, the
    means of the periods' own (:func:`period_fundamentals`, transient included in ``F_all``, ``G_all``)."""
    analysed = slice(config.transient, config.transient + config.periods)
    return Fundamentals(force=complex(F_all[analysed].mean()), accel=complex(G_all[analysed].mean()))


def _check_valid(series: TimeSeries, config: RunConfig) -> str:
    for name in ("z_m", "zdot_m_s", "F_N", "gamma_m_s2", "fp_floor_N", "fp_wall_N"):
        if not np.isfinite(series.column(name)).all():
            return f"the engine's {name} holds non-finite values"
    bed = settling.from_meta(series.meta)
    if bed is not None and config.n_particles and config.settle_check:
        reason = settling.verdict(bed, config.settle_auto, config.settle_cap_s)
        if reason:
            return reason
    n = series.column("n_grains")
    if n.size and n.min() < config.n_particles:
        return f"{int(config.n_particles - n.min())} sphere(s) left the simulation domain"
    wall = series.meta.get("wall_height_m")
    if wall is not None and config.n_particles:
        top = series.column("z_high_m") - series.floor_height_m() + config.max_radius_m
        if series.meta.get("lid"):
            # a sphere pressed against the lid overlaps it; its centre above the lid has gone through
            if top.max() - config.max_radius_m > wall:
                top_name = "the cavity's top" if series.meta.get("cavity") else "the lid"
                return f"a sphere went through {top_name} at {wall:.4g} m above the floor"
        elif top.max() > wall:
            return f"a sphere rose to {top.max():.4g} m above the floor, over the {wall:.4g} m walls"
    return ""


def settle_fields(series: TimeSeries) -> dict:
    """The result's record of the settling (:mod:`pdsim.model.settling`): how long, and the bed's state at
    the drive's start where the engine measured it."""
    nan = float("nan")
    bed = settling.from_meta(series.meta)
    return {"settle_time_s": float(series.meta.get("settle_time_s", nan)),
            "settle_ke_over_pe": nan if bed is None else bed.ke_over_pe,
            "settle_weight_carried": nan if bed is None else bed.carried}


def gap_at_start_m(series: TimeSeries, config: RunConfig) -> float:
    """The gap between the bed's highest sphere and the lid at the drive's start, m (nan for the open
    box): a lid placed at a gap above the settled bed has it; under a lid at a height, the bed's top
    sets it."""
    if "lid_gap_m" in series.meta:
        return float(series.meta["lid_gap_m"])
    lid = series.meta.get("lid_height_m")
    if lid is None or not config.n_particles or not len(series.column("z_m")):
        return float("nan")
    top = series.column("z_high_m")[0] - np.atleast_1d(series.floor_height_m())[0] + config.max_radius_m
    return float(lid - top)


def motion_phase(series: TimeSeries, rows: slice, omega: float, phi_z: float) -> np.ndarray:
    """Phase in [0, 2 pi) of each sample window's middle within the box motion z_1 = A cos(psi), counted
    from the start of quarter (1) of Fig. 3(a), so that quarter q (0-3) is ``phase // (pi/2)``.

    With psi = w t + phi_z, the quarters in time order are (1) psi in [pi/2, pi): below equilibrium,
    moving down; (2) [pi, 3pi/2): below, moving up; (3) [3pi/2, 2pi): above, moving up; (4)
    [0, pi/2): above, moving down.
    """
    t_mid = series.column("t_s")[rows] - 0.5 * series.sample_interval_s
    return np.mod(omega * t_mid + phi_z - math.pi / 2.0, 2.0 * math.pi)


def _quarter_impulses(series: TimeSeries, rows: slice, omega: float, phi_z: float, periods: int) -> list:
    """Impulse of F_p per period in quarters (1)-(4) of the box motion (:func:`motion_phase`).

    w T = 2 pi: a sample's quarter depends only on its place in the period, so the impulses are summed
    over the periods first, place by place, then by quarter.
    """
    s = series.samples_per_period
    first_period = slice(rows.start, rows.start + s)
    quarter = np.minimum((motion_phase(series, first_period, omega, phi_z) // (math.pi / 2.0)).astype(int), 3)
    by_place = (series.fp_N[rows] * series.sample_interval_s).reshape(-1, s).sum(axis=0)
    return [float(by_place[quarter == q].sum() / periods) for q in range(4)]


def impulse_by_phase(series: TimeSeries, config: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 3(d-f): the impulse I = F_p tau of every sample window (tau the sample interval) and the
    window's phase within the period as a fraction in [0, 1) from the start of quarter (1), gathered
    over all analysed periods."""
    config = stopping.analysed(config, series)
    rows = analysed_indices(series, config.transient, config.periods)
    omega = config.omega_rad_s
    phi_z = whole(*period_fundamentals(series, config), config).displacement_phase
    phase = motion_phase(series, rows, omega, phi_z) / (2.0 * math.pi)
    return phase, series.fp_N[rows] * series.sample_interval_s


def analyse(
    series: TimeSeries,
    config: RunConfig,
    *,
    wall_s: float = float("nan"),
    steps: int | None = None,
    workdir: str = "",
    periods: tuple[np.ndarray, np.ndarray] | None = None,
) -> Result:
    """m, eta and their uncertainties, plus the conservation checks, for one run.

    An adaptive run (``target_error``) is analysed over the periods it ran, and says why it stopped.
    """
    asked = config
    config = stopping.analysed(config, series)
    M = config.primary.mass_kg
    g = config.primary.gravity_m_s2
    mp = config.particles_mass_kg
    omega = config.omega_rad_s
    common = dict(
        confinement=config.confinement,
        drive=config.drive,
        engine=series.meta.get("engine", config.engine),
        frequency_hz=float(config.frequency_hz),
        amplitude_m=drive.amplitude_m(config),
        target_accel_g=drive.target_accel_g(config),
        particles=config.n_particles,
        mp_kg=mp,
        n_periods=config.periods,
        transient_periods=config.transient,
        blocks=config.n_blocks,
        steps=int(timestep.total_steps_for(config, config.periods, series.meta.get("settle_steps"))
                  if steps is None else steps),
        dt_s=timestep.time_grid(config).dt_s,
        wall_s=float(wall_s),
        workdir=str(workdir),
        static_z_m=_static_z_m(config),
        weight_N=-mp * g,
        **settle_fields(series),
    )
    rows = analysed_indices(series, config.transient, config.periods)
    reason = _check_valid(series, config)
    nan = float("nan")

    def invalid(why: str, **known) -> Result:
        return Result(
            **{**common, "measured_accel_g": nan, **known}, m_kg=nan, m_err_kg=nan, m_over_mp=nan,
            m_over_mp_err=nan, eta=nan, eta_err=nan, eta_over_mass_ratio=nan, eta_over_mass_ratio_err=nan,
            mean_z_m=float(series.column("z_m")[rows].mean()), mean_fp_N=float(series.fp_N[rows].mean()),
            valid=False, invalid_reason=why, stop_reason=stopping.INVALID if asked.adaptive else "",
        )

    if reason:
        return invalid(reason)

    # over whole periods the fundamentals of the run and of its blocks are means of the periods' (Eqs. 9-10)
    F_all, G_all = period_fundamentals(series, config) if periods is None else periods
    fund = whole(F_all, G_all, config)
    m = fund.apparent_mass_kg(M)
    eta = fund.loss_factor
    analysed = slice(config.transient, config.transient + config.periods)
    per_block = [Fundamentals(force=complex(F.mean()), accel=complex(G.mean()))
                 for F, G in zip(np.array_split(F_all[analysed], config.n_blocks),
                                 np.array_split(G_all[analysed], config.n_blocks))]
    m_blocks = np.array([f.apparent_mass_kg(M) for f in per_block])
    eta_blocks = np.array([f.loss_factor for f in per_block])

    def stderr(values: np.ndarray) -> float:
        return float(values.std(ddof=1) / math.sqrt(values.size)) if values.size > 1 else nan

    est_m = statistics.estimate(m, statistics.influence_m(F_all, G_all, fund.force, fund.accel), config.transient)
    est_eta = statistics.estimate(
        eta, statistics.influence_eta(F_all, G_all, fund.force, fund.accel, eta), config.transient)
    m_err, eta_err = est_m.error, est_eta.error
    Gm = fund.accel
    # A_gamma/g = 2 |G| / g: its per-period influence is 2 Re(conj(G) dG_k) / (|G| g)
    est_accel = statistics.estimate(2 * abs(Gm) / g, 2 * np.real(np.conj(Gm) * (G_all - Gm)) / (abs(Gm) * g),
                                    config.transient)
    # steady means the envelope too: A_gamma's per-period amplitude equilibrated, and not drifting at the end
    envelope_g = 2.0 * np.abs(G_all[analysed]) / g
    envelope_drift, envelope_drift_err = statistics.drift(envelope_g)
    drifts = abs(envelope_drift) > ENVELOPE_DRIFT_SIGMAS * envelope_drift_err
    start = steady_start(((est_m, mp), (est_eta, 1.0), (est_accel, est_accel.value)), config.transient, drifts)
    notes = []
    if start > config.transient:
        notes.append(f"the steady state starts at period {start}, after the {config.transient} discarded")
    if drifts:
        notes.append(f"the envelope of A_gamma/g still drifts by {envelope_drift:+.3g} ± {envelope_drift_err:.2g} "
                     "over the analysed periods: discard more (transient = \"auto\") or run longer")
    for name, est in (("m", est_m), ("eta", est_eta)):
        if not est.n_eff >= statistics.N_EFF_MIN:
            notes.append(f"n_eff of {name} is {est.n_eff:.1f} < {statistics.N_EFF_MIN:g}")
    ratio = config.mass_ratio
    accel_g = fourier.amplitude(fund.accel) / g
    audited = energy.audit(series.meta, config.periods, omega, M + m, accel_g * g, mp)
    why = energy.verdict(audited, accel_g)
    if why:
        return invalid(why, measured_accel_g=accel_g, **audited)
    quarters = _quarter_impulses(series, rows, omega, fund.displacement_phase, config.periods)
    total = sum(quarters)

    result = Result(
        **common,
        measured_accel_g=accel_g,
        m_kg=m,
        m_err_kg=m_err,
        m_over_mp=m / mp if mp else nan,
        m_over_mp_err=m_err / mp if mp else nan,
        eta=eta,
        eta_err=eta_err,
        eta_over_mass_ratio=eta / ratio if mp else nan,
        eta_over_mass_ratio_err=eta_err / ratio if mp else nan,
        mean_z_m=float(series.column("z_m")[rows].mean()),
        mean_fp_N=float(series.fp_N[rows].mean()),
        impulse_quarters_N_s=quarters,
        impulse_fraction_12=(quarters[0] + quarters[1]) / total if total else nan,
        # the inelastic bouncing ball model is of the open box and of one kind of sphere
        ibbm_eta_over_mass_ratio=(ibbm.loss_factor_over_mass_ratio(accel_g) if accel_g > 1
                                  and not series.meta.get("lid") and not config.grains.polydisperse
                                  and not config.grains.mixed else nan),
        lid_gap_at_start_m=gap_at_start_m(series, config),
        **receptance(fund, config),
        measured_accel_g_err=est_accel.error,
        m_err_blocks_kg=stderr(m_blocks),
        eta_err_blocks=stderr(eta_blocks),
        g_m=est_m.inefficiency,
        g_eta=est_eta.inefficiency,
        n_eff_m=est_m.n_eff,
        n_eff_eta=est_eta.n_eff,
        equilibration_period=start,
        envelope_drift_g=envelope_drift,
        envelope_drift_err_g=envelope_drift_err,
        **audited,
        converged=not notes,
        convergence_note="; ".join(notes),
    )
    return dataclasses.replace(result, stop_reason=stopping.stop_reason(asked, result))


def steady_start(estimates, transient: int, drifts: bool) -> int:
    """The run's start of the steady state: the latest of its estimates' (m, eta, A_gamma), each given with
    its scale (m_p, 1, A_gamma). A start after the ``transient`` counts as the transient when the envelope
    does not drift and dropping the periods before it would move its estimate by no more than
    :data:`START_SHIFT_SIGMAS` errors or by no more than :data:`START_SHIFT_FLOOR` of its scale: the
    detection's noise, or a settling too small to matter."""
    def counted(est, scale: float) -> int:
        late = est.equilibration_period > transient
        small = (abs(est.start_shift_z) <= START_SHIFT_SIGMAS
                 or abs(est.start_shift) <= START_SHIFT_FLOOR * abs(scale))
        return transient if late and not drifts and small else est.equilibration_period
    return max(counted(est, scale) for est, scale in estimates)


def _static_z_m(config: RunConfig) -> float:
    """Where the momentum balance puts the mean position: -(M + m_p) g / K along z, 0 sideways; nan on a
    structure of modes (their table gives no static deflection)."""
    if config.primary.modes:
        return float("nan")
    return drive.rest_position_m(config)


def receptance(fund: Fundamentals, config: RunConfig) -> dict:
    """A force-driven run's receptance: |Z_1| / F and phi_z, with Z_1 = -G / w^2 the displacement's
    fundamental (A_z = 2 |G| / w^2, as A_gamma = 2 |G|); empty for base excitation."""
    if not drive.force_driven(config):
        return {}
    force = drive.force_amplitude_N(config)
    return {"force_amplitude_N": force,
            "receptance_m_N": 2.0 * abs(fund.accel) / (config.omega_rad_s**2 * force),
            "receptance_phase_rad": float(np.angle(-fund.accel))}


def period_fundamentals(series: TimeSeries, config: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """(F_k, G_k): the Eq. (9)-(10) fundamentals of F and gamma in every period of the drive."""
    F, G = period_components(series, stopping.analysed(config, series), ("F_N", "gamma_m_s2"))
    return F, G


def period_components(series: TimeSeries, config: RunConfig, names) -> list[np.ndarray]:
    """The fundamental of each column of ``names`` in every period of the drive (transient included),
    each over its own analysis window (:func:`signal`); ``config`` as analysed."""
    rows = analysed_indices(series, 0, config.transient + config.periods)
    out = []
    for name in names:
        values, t, window = signal(series, rows, name)
        out.append(fourier.per_period(values, t, config.omega_rad_s, series.samples_per_period, window))
    return out
