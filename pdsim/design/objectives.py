"""What a design is scored by, from its finished runs: a point objective from the seeds' pooled m and
eta at the operating point, or a response objective from its surfaces and the resonance peak they give
in the envelope's band.

A response objective fits the design's surfaces of m and eta to its runs over the envelope's grid, with
the seeds, and finds the resonance peak in the band by harmonic balance
(:func:`pdsim.design.response.peak`): the reduction is 1 - Z_peak / Z_peak of the primary alone, with the
peak's error from the surfaces' posterior. A design whose response still leaves its surface is
reported and left out.
"""

from __future__ import annotations

import math
from pathlib import Path

from pdsim.errors import ConfigError

OBJECTIVES = {
    "eta": "the loss factor eta",
    "eta_per_mass_ratio": "eta/(m_p/M), the loss per added mass ratio",
    "eta_per_kg": "eta/m_p, the loss per kilogram of grains",
    "peak_reduction": "1 - Z_peak/Z_peak alone, the share of the structure's resonance peak taken off",
    "peak_reduction_per_mass_ratio": "the peak reduction per added mass ratio m_p/M",
    "negative_mass": "-m/m_p, how far the apparent mass falls below zero (maximised: the most negative m)",
}
RESPONSE_OBJECTIVES = ("peak_reduction", "peak_reduction_per_mass_ratio")

DETAILS = ("peak_hz", "peak_hz_err", "peak_z_m", "peak_z_err_m", "alone_peak_z_m")
"""What a response objective's evaluation reports beside its value: its peak, and the primary alone's."""


def objective_of(name: str, eta: float, mp_kg: float, mass_ratio: float) -> float:
    if name == "eta":
        return eta
    if name == "eta_per_mass_ratio":
        return eta / mass_ratio
    return eta / mp_kg


def of_point(objective: str, campaign):
    """A point objective from a design's finished runs (one state point, its seeds pooled): (value, error,
    m_p, details), NaNs and {"reason": ...} if no run finished valid."""
    row = campaign.table(pooled=True).iloc[0]
    quantity = "m_over_mp" if objective == "negative_mass" else "eta_over_mass_ratio"
    value = row.get(quantity)
    value = math.nan if value is None else float(value)
    if row.get("status") != "complete":
        return math.nan, math.nan, math.nan, {"reason": "no finished valid run"}
    if not math.isfinite(value):
        # the one pooling rule (pdsim.analysis.pooling) gave the seeds no number
        return math.nan, math.nan, math.nan, {"reason": "its seeds have no pooled number: fewer than 4 were measured "
                                              "steady and their runs did not converge (docs/statistics.md); give "
                                              "more seeds or longer runs (base.periods)"}
    config = campaign.points[0].config
    mp = config.particles_mass_kg
    if objective == "negative_mass":  # the seeds' pooled m/m_p and its error
        return -value, float(row["m_over_mp_err"]), mp, {}
    ratio = mp / config.primary.mass_kg
    # the seeds' eta/(m_p/M) and its error (the larger of their spread's and the runs' own), as eta
    eta, eta_err = value * ratio, float(row["eta_over_mass_ratio_err"]) * ratio
    return objective_of(objective, eta, mp, ratio), objective_of(objective, eta_err, mp, ratio), mp, {}


def of_response(envelope, objective: str, campaign, surface_path: Path, surface=None):
    """A response objective from a design's finished runs over the grid of ``envelope`` (or from the
    ``surface`` its runs sampled themselves to): its surfaces (saved to ``surface_path``, beside its
    campaign file), the peak in the band, the reduction and its error; (value, error, m_p, details), NaNs
    and the reason if the surfaces cannot be fitted or the response leaves them."""
    from pdsim.design import response, surrogate

    mp, scale = _scale(objective, campaign.points[0].config)
    try:
        if surface is None:
            surface = surrogate.of_campaign(campaign)
        surface.save(surface_path)
        from pdsim.design.envelope import structure

        primary = structure(envelope, response.primary_of(surface.damper["primary"]))
        top = response.peak(surface, primary, envelope.band_hz, envelope.level, envelope.excitation)
    except ConfigError as err:
        hint = " (widen objective.surface.accel_g, or narrow objective.band_hz)" if err.parameter == "band" else ""
        return math.nan, math.nan, mp, {"reason": f"{err.parameter}: {err.reason}{hint}"}
    details = dict(zip(DETAILS, (top.frequency_hz, top.frequency_err_hz, top.z_m, top.z_err_m, top.alone_z_m)))
    return top.reduction * scale, top.z_err_m / top.alone_z_m * scale, mp, details


def _scale(objective: str, config) -> tuple[float, float]:
    """A response objective's design: its grains' mass m_p, and what its reduction is multiplied by (1, or
    1/(m_p/M) per mass ratio)."""
    mp = config.particles_mass_kg
    return mp, (config.primary.mass_kg / mp if objective == "peak_reduction_per_mass_ratio" else 1.0)


CONFIRMED = ("confirmed_peak_hz", "confirmed_peak_z_m", "confirmed_peak_z_err_m")
"""What a response objective's confirmation reports beside its value: the peak its direct runs measured."""


def of_direct(objective: str, campaign, alone_z_m: float):
    """A response objective from a design's direct runs at the envelope's level, across a few frequencies
    around its predicted peak (:mod:`pdsim.design.confirm`): the peak measured there (the largest Z, with
    its seeds' error: :func:`pdsim.design.check.measured_peak`) against the primary alone's ``alone_z_m``;
    (value, error, m_p, details), NaNs and the reason if no frequency was measured. A peak measured at the
    edge of the frequencies, or beside one not measured, is said in ``details["reason"]``: the true peak
    may lie beyond it, higher."""
    from pdsim.design import check

    config = campaign.points[0].config
    mp, scale = _scale(objective, config)
    measured = check.direct(campaign).sort_values("frequency_hz").reset_index(drop=True)
    if not len(measured) or measured["measured_accel_g"].isna().all():
        return math.nan, math.nan, mp, {"reason": "no frequency measured: too few of its seeds finished steady "
                                        "to pool (more confirm_seeds, or longer runs)"}
    ran = sorted({p.config.frequency_hz for p in campaign.points})
    measured = measured[measured["measured_accel_g"].notna()].reset_index(drop=True)
    _, peak = check.measured_peak(measured, config.primary.gravity_m_s2)
    z, z_err = peak["measured_peak_z_m"], peak["measured_peak_z_err_m"]
    notes = []
    if len(ran) > 1 and peak["measured_peak_hz"] in (ran[0], ran[-1]):
        notes.append(f"the largest response is at the edge of the frequencies run ({peak['measured_peak_hz']:g} "
                     "Hz): the peak may lie beyond, higher")
    if len(measured) < len(ran):
        notes.append(f"{len(ran) - len(measured)} of the {len(ran)} frequencies not measured (too few seeds "
                     "steady to pool)")
    if measured["steady_note"].fillna("").astype(bool).any():
        notes.append("some runs' steady state starts after their discarded periods")
    details = dict(zip(CONFIRMED, (peak["measured_peak_hz"], z, z_err)))
    details["reason"] = "; ".join(notes)
    return (1.0 - z / alone_z_m) * scale, z_err / alone_z_m * scale, mp, details
