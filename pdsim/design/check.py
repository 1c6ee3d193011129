"""The predicted response against the directly simulated one: a campaign that drives the damper on its
primary through the base at fixed amplitudes U across frequencies (with seeds), each point's measured
A_gamma/g against the harmonic balance's (:mod:`pdsim.design.response`) at the same U and f.

Harmonic balance keeps the fundamental only. How far that holds is measured on the runs themselves:
each run's higher harmonics' share of its acceleration, sqrt(sum_k>=2 |c_k|^2) / |c_1| of gamma(t) over
its analysed periods.
"""

from __future__ import annotations

import math

import numpy as np

AGREE_SIGMAS = 3.0
"""A prediction agrees with a measurement within this many combined standard errors."""

from pdsim.design.levels import LEVELS, excitation_of, level_label


def harmonics_share(gamma: np.ndarray, samples_per_period: int, periods: int) -> float:
    """sqrt(sum_k>=2 |c_k|^2) / |c_1| of the last ``periods`` whole periods of ``gamma``."""
    n = samples_per_period * periods
    if periods < 1 or len(gamma) < n:
        return math.nan
    spectrum = np.fft.rfft(gamma[-n:] - gamma[-n:].mean())
    bins = np.arange(periods, len(spectrum), periods)  # the drive's harmonics: every periods-th bin
    c = np.abs(spectrum[bins])
    return float(np.sqrt((c[1:] ** 2).sum()) / c[0]) if len(c) and c[0] > 0 else math.nan


def direct(campaign):
    """The campaign's points (pooled over seeds): base amplitude, frequency, measured A_gamma/g and its
    error, and the runs' mean higher-harmonics share."""
    from pdsim.rundir.layout import RunDir
    from pdsim.rundir.timeseries import TimeSeries

    runs, pooled = campaign.tables()
    shares = {}
    for _, run in runs[runs["status"] == "complete"].iterrows():
        path = campaign.spec.runs_dir / run["key"]
        try:
            series = TimeSeries.load(RunDir(path).timeseries)
        except Exception:  # a run whose series is gone keeps its numbers, without this check
            continue
        shares.setdefault(run["point"], []).append(
            harmonics_share(series.column("gamma_m_s2"), series.samples_per_period, int(run["n_periods"])))
    pooled = pooled[pooled["status"] == "complete"].copy()
    # a pooled row holds the seeds' combined numbers; the base amplitude (or the force) is each of its runs'
    from pdsim.campaign.keys import point_key
    from pdsim.model import drive

    configs = {point_key(p.config): p.config for p in campaign.points}
    if any(drive.force_driven(c) for c in configs.values()):
        # a force-driven point's force, as its runs drove it (given, or from accel_g: pdsim.model.drive)
        pooled["force_N"] = pooled["point"].map({k: drive.force_amplitude_N(c) for k, c in configs.items()})
    else:
        pooled["amplitude_m"] = pooled["point"].map(runs.groupby("point")["amplitude_m"].first())
    pooled["harmonics_share"] = [float(np.mean(shares[p])) if shares.get(p) else math.nan for p in pooled["point"]]
    late = _unsteady(runs)
    pooled["steady_note"] = [late.get(p, "") for p in pooled["point"]]
    return pooled


def _unsteady(runs) -> dict:
    """point -> a note naming its runs whose steady state (pdsim's equilibration test) starts after the
    periods they discarded: their measured amplitude mixes in the approach to it."""
    late = runs[(runs["status"] == "complete") & (runs["equilibration_period"] > runs["transient_periods"])]
    return {point: "steady state starts at period " + ", ".join(f"{int(e)}" for e in group["equilibration_period"])
            + f" (seeds {', '.join(str(int(x)) for x in group['seed'])}), after the {int(group['transient_periods'].iloc[0])}"
            " discarded" for point, group in late.groupby("point")}


def compare(surface, primary, measured, draws: int = 48):
    """One row per measured point: its A_gamma/g, the prediction's fixed point nearest it (and every
    branch there), the difference and whether it agrees within :data:`AGREE_SIGMAS` combined errors (the
    measurement's and half the prediction's band)."""
    import pandas as pd

    from pdsim.design import response
    from pdsim.errors import ConfigError

    excitation = excitation_of(measured)
    column = LEVELS[excitation]
    out = []
    for _, row in measured.iterrows():
        f, u = float(row["frequency_hz"]), float(row[column])
        a, a_err = float(row["measured_accel_g"]), float(row.get("measured_accel_g_err", math.nan))
        if not math.isfinite(a):
            # its seeds were not pooled (too few of them measured steady: pdsim.analysis.pooling)
            out.append({column: u, "frequency_hz": f, "measured_accel_g": a, "measured_accel_g_err": a_err,
                        "harmonics_share": row.get("harmonics_share", math.nan),
                        "steady_note": row.get("steady_note", ""), "predicted_accel_g": math.nan, "branches": 0,
                        "agree": False, "note": "not measured: too few of its seeds were measured steady to pool"})
            continue
        try:
            fixed = response.predict(surface, primary, [f], u, excitation, draws=draws).dropna(subset=["accel_g"])
        except ConfigError as err:
            fixed, note = None, err.reason
        else:
            note = "" if len(fixed) else "no fixed point in the sampled accelerations"
        base = {column: u, "frequency_hz": f, "measured_accel_g": a, "measured_accel_g_err": a_err,
                "harmonics_share": row.get("harmonics_share", math.nan), "steady_note": row.get("steady_note", "")}
        if fixed is None or not len(fixed):
            out.append({**base, "predicted_accel_g": math.nan, "branches": 0, "agree": False, "note": note})
            continue
        near = fixed.loc[(fixed["accel_g"] - a).abs().idxmin()]
        band = 0.5 * (near["accel_hi_g"] - near["accel_lo_g"])
        tolerance = AGREE_SIGMAS * math.hypot(a_err if math.isfinite(a_err) else 0.0, band)
        out.append({**base, "predicted_accel_g": float(near["accel_g"]), "predicted_lo_g": float(near["accel_lo_g"]),
                    "predicted_hi_g": float(near["accel_hi_g"]), "stable": bool(near["stable"]),
                    "branches": len(fixed), "difference_g": float(near["accel_g"]) - a, "tolerance_g": tolerance,
                    "agree": abs(float(near["accel_g"]) - a) <= tolerance, "note": ""})
    return pd.DataFrame(out)


def measured_peak(rows, g: float) -> tuple[int, dict]:
    """The resonance peak measured at one level (``rows``: its points sorted by frequency, indexed from 0,
    at least one measured): the index of the sampled frequency with the largest Z = A_gamma g / w^2, and
    that peak's frequency, its resolution (half the spacing of its neighbours), Z and Z's error."""
    w2 = (2.0 * math.pi * rows["frequency_hz"]) ** 2
    z = rows["measured_accel_g"] * g / w2
    k = int(z.idxmax())
    f = rows["frequency_hz"].to_numpy(float)
    spacing = np.diff(f)
    resolution = 0.5 * min(spacing[max(k - 1, 0)] if k > 0 else math.inf,
                           spacing[k] if k < len(spacing) else math.inf)
    z_err = float(rows["measured_accel_g_err"].iloc[k] * g / w2.iloc[k])
    return k, {"measured_peak_hz": f[k], "measured_peak_resolution_hz": resolution,
               "measured_peak_z_m": float(z.iloc[k]), "measured_peak_z_err_m": z_err}


def peaks(surface, primary, compared, draws: int = 48):
    """One row per base amplitude: the resonance peak measured and predicted, as their own quantities.

    Measured: the sampled frequency with the largest Z = A_gamma g / w^2, with its error; its frequency
    is known to half the spacing of its neighbours. Predicted on the same frequencies (the fixed point
    :func:`compare` matched at each), so that both peaks are sampled alike; and the prediction's own
    peak between the sampled frequencies (:func:`pdsim.design.response.peak`), where the surface holds
    the response. Agreement: Z within :data:`AGREE_SIGMAS` combined errors, and the same frequency."""
    import pandas as pd

    from pdsim.design import response
    from pdsim.errors import ConfigError

    g = primary.gravity_m_s2
    excitation = excitation_of(compared)
    column = LEVELS[excitation]
    out = []
    for u, rows in compared.groupby(column):
        rows = rows.sort_values("frequency_hz").reset_index(drop=True)
        w2 = (2.0 * math.pi * rows["frequency_hz"]) ** 2
        f = rows["frequency_hz"].to_numpy(float)
        k, measured = measured_peak(rows, g)
        z_err = measured["measured_peak_z_err_m"]
        row = {column: float(u), **measured}
        zp = rows["predicted_accel_g"] * g / w2
        if not math.isfinite(zp.iloc[k]):
            # no prediction where the measured peak is: a peak over the other frequencies would mislead
            why = rows["note"].iloc[k] if "note" in rows else None
            row["peak_note"] = (f"no prediction at the measured peak's {f[k]:g} Hz: "
                                f"{why if isinstance(why, str) and why else 'the response lies outside the surface'}")
        elif zp.notna().any():
            j = int(zp.idxmax())
            band = 0.5 * (rows["predicted_hi_g"].iloc[j] - rows["predicted_lo_g"].iloc[j]) * g / w2.iloc[j]
            tolerance = AGREE_SIGMAS * math.hypot(z_err, band)
            agree = abs(zp.iloc[j] - row["measured_peak_z_m"]) <= tolerance
            row.update(predicted_peak_hz=f[j], predicted_peak_z_m=float(zp.iloc[j]), predicted_peak_z_err_m=band,
                       peak_z_agree=bool(agree), peak_hz_agree=bool(j == k), peak_note="")
        try:
            top = response.peak(surface, primary, (f.min(), f.max()), float(u), excitation, draws=draws)
        except ConfigError as err:
            row["between_note"] = err.reason
        else:
            row.update(between_peak_hz=top.frequency_hz, between_peak_hz_err=top.frequency_err_hz,
                       between_peak_z_m=top.z_m, between_peak_z_err_m=top.z_err_m, between_note="")
        out.append(row)
    return pd.DataFrame(out)


CURVE_POINTS = 81
"""Frequencies the check's figure draws the prediction at."""


def peak_line(top) -> str:
    """One amplitude's peaks, measured against predicted, in words."""
    import math

    excitation = "force" if math.isfinite(top.get("force_N", math.nan)) else "base"
    level = top["force_N"] if excitation == "force" else top["amplitude_m"]
    line = (f"{level_label(excitation, level)}: peak measured Z = {top['measured_peak_z_m'] * 1e3:.4g} ± "
            f"{top['measured_peak_z_err_m'] * 1e3:.2g} mm at {top['measured_peak_hz']:.4g} Hz")
    if math.isfinite(top.get("predicted_peak_z_m", math.nan)):
        verdict = "agree" if top["peak_z_agree"] and top["peak_hz_agree"] else "disagree"
        line += (f", predicted {top['predicted_peak_z_m'] * 1e3:.4g} ± {top['predicted_peak_z_err_m'] * 1e3:.2g} mm "
                 f"at {top['predicted_peak_hz']:.4g} Hz ({verdict})")
    elif isinstance(top.get("peak_note"), str) and top["peak_note"]:
        line += f"; {top['peak_note']}"
    if math.isfinite(top.get("between_peak_z_m", math.nan)):
        line += (f"; between the sampled frequencies the prediction peaks at {top['between_peak_z_m'] * 1e3:.4g} ± "
                 f"{top['between_peak_z_err_m'] * 1e3:.2g} mm, {top['between_peak_hz']:.4g} ± "
                 f"{top['between_peak_hz_err']:.2g} Hz")
    elif top.get("between_note"):
        line += f"; between the sampled frequencies: {top['between_note']}"
    return line


def driven(campaign, surface):
    """What the direct runs drove the damper with: their structure of modes (``primary.modes`` in the campaign's
    base), else the primary the surface was measured on."""
    from pdsim.design import response
    from pdsim.errors import ConfigError

    primary = campaign.points[0].config.primary
    if any(p.config.primary.modes != primary.modes or p.config.primary.excitation != primary.excitation
           for p in campaign.points):
        raise ConfigError("campaign", "sweeps the modes or the excitation; a check compares one structure's response")
    if primary.modes:
        return response.structure_of(primary, primary.excitation)
    return response.primary_of(surface.damper["primary"])


def write(surface, measured, out, say, primary=None) -> None:
    """``design check``'s outputs in ``out`` from the measured points (:func:`direct`): check.csv, peaks.csv
    and check.png, each said as it is made; ``primary`` what the runs drove (:func:`driven`; None: the
    surface's primary). A shipped check is redone from its own check.csv's measured columns the same way when
    its surface is refitted (docs/studies/surfaces_refit.py)."""
    from pathlib import Path

    from pdsim.design import figure, response
    from pdsim.rundir.layout import atomic_write_text

    out = Path(out)
    primary = response.primary_of(surface.damper["primary"]) if primary is None else primary
    say(f"predicting the response at {len(measured)} measured points (about a second each)")
    table = compare(surface, primary, measured)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "check.csv", table.to_csv(index=False))
    say("finding the peaks, measured and predicted")
    tops = peaks(surface, primary, table)
    atomic_write_text(out / "peaks.csv", tops.to_csv(index=False))
    lo, hi = surface.frequency_hz.min(), surface.frequency_hz.max()
    f = np.linspace(max(lo, measured["frequency_hz"].min()), min(hi, measured["frequency_hz"].max()), CURVE_POINTS)
    curves = {}
    say(f"drawing the predicted response at {CURVE_POINTS} frequencies")
    excitation = excitation_of(measured)
    for u in sorted(measured[LEVELS[excitation]].unique()):
        curves[u] = response.predict(surface, primary, f, float(u), excitation)
    figure.draw_check(curves, table, primary, out / "check.png", tops, excitation)
    agree = int(table["agree"].sum())
    late = table["steady_note"].fillna("").astype(bool)
    if late.any():
        say(f"{int(late.sum())} points have runs whose steady state starts after their discarded periods "
            f"({int(table.loc[late, 'agree'].sum())} of them agree): see steady_note in check.csv")
    unmeasured = int(table["measured_accel_g"].isna().sum())
    if unmeasured:
        say(f"{unmeasured} points not measured: too few of their seeds were measured steady to pool (run more seeds, "
            "or longer)")
    say(f"{agree} of {len(table) - unmeasured} measured points agree within {AGREE_SIGMAS:g} combined errors; higher harmonics "
        f"{np.nanmin(table['harmonics_share']):.2g}-{np.nanmax(table['harmonics_share']):.2g} of the fundamental "
        f"-> {out / 'check.csv'}, {out / 'check.png'}")
    for _, top in tops.iterrows():
        say(peak_line(top))
    say(f"peaks -> {out / 'peaks.csv'}")

