"""Figs. 2-5 of the paper and the sensitivity figure, from a :class:`~.study.Study`.

Each function writes ``<name>.png`` and ``<name>.pdf`` (or the ``formats`` it is given) into a directory and
returns the paths.
Every figure uses the same symbol and colour per confinement; runs of the native engine are
filled, LIGGGHTS's open. Error bars are the seed-aware errors of :func:`.study.pooled`. Every figure
the report draws, these and the others, is named in :mod:`.gallery`.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

from pdsim.studies.paper.drawing import plt, save  # first: matplotlib without a display, before pyplot

import matplotlib.colors
import matplotlib.ticker
import numpy as np
import pandas as pd

from pdsim.analysis import ibbm
from pdsim.model.confinements import CONFINEMENTS
from pdsim.studies.paper import claims
from pdsim.studies.paper.extracts import FIG5_ACCELS
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import Study, knob

MARKERS = {"1d": "o", "q1d": "s", "q2d": "^", "3d": "D"}
COLOURS = {"1d": "tab:blue", "q1d": "tab:orange", "q2d": "tab:green", "3d": "tab:red"}
ACCEL = "$A_\\gamma/g$ (measured)"
M_LABEL = "$m/m_p$"
ETA_LABEL = "$\\eta\\,/\\,(m_p/M)$"


def _series(ax, points: pd.DataFrame, conf: str, column: str, engine: str, positive_only: bool = False,
            label: bool = True):
    rows = points[(points["confinement"] == conf) & (points["engine"] == engine)]
    if positive_only:
        rows = rows[rows[column] > 0]
    if rows.empty:
        return
    filled = engine == "native"
    name = LABELS[conf] + ("" if filled else " (LIGGGHTS)")
    ax.errorbar(rows["measured_accel_g"], rows[column], yerr=rows[f"{column}_err"], marker=MARKERS[conf],
                color=COLOURS[conf], mfc=COLOURS[conf] if filled else "white", ms=4 if filled else 6, lw=0.8,
                ls="-" if filled else "none", capsize=1.5, label=name if label else None, zorder=3 if filled else 4)


def _log_axes(ax):
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    ax.xaxis.set_major_formatter(plain)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks([1, 2, 3, 5, 10, 20])


def accel_panels(points: pd.DataFrame, out_dir: Path, name: str, title: str, low_frequency: bool,
                 formats: tuple[str, ...] | None = None) -> list[Path]:
    """Figs. 2 and 4: (a) m/m_p log-log with (A/g)^-1 and ^-2, (b) eta/(m_p/M) with 2 (A/g)^-1,
    (c, d) the same on linear axes, where m < 0 shows, with the IBBM of Eqs. (12)-(14)."""
    if points.empty:
        raise ValueError(f"{name}: no state point to draw")
    fig, axes = plt.subplots(2, 2, figsize=(7.0, 6.0))
    a_max = float(points["measured_accel_g"].max())
    grid = np.geomspace(1.0, 1.1 * a_max, 400)
    confinements = [c for c in CONFINEMENTS if c in set(points["confinement"])]
    for conf in confinements:
        for engine in ("native", "liggghts"):
            _series(axes[0, 0], points, conf, "m_over_mp", engine, positive_only=True)
            _series(axes[0, 1], points, conf, "eta_over_mass_ratio", engine, positive_only=True)
            _series(axes[1, 0], points, conf, "m_over_mp", engine)
            _series(axes[1, 1], points, conf, "eta_over_mass_ratio", engine)
    axes[0, 0].plot(grid, 1 / grid, "k-", lw=0.8, label="$(A_\\gamma/g)^{-1}$ (IBBM, Eq. 14)")
    axes[0, 0].plot(grid, grid**-2.0, "k--", lw=0.8, label="$(A_\\gamma/g)^{-2}$")
    axes[0, 1].plot(grid, 2 / grid, "k-", lw=0.8, label="$2(A_\\gamma/g)^{-1}$ (Eq. 13)")
    axes[1, 0].plot(grid, 1 / grid, "k-", lw=0.8, label="$(A_\\gamma/g)^{-1}$")
    axes[1, 1].plot(grid, 2 / grid, "k-", lw=0.8, label="$2(A_\\gamma/g)^{-1}$ (Eq. 13)")
    if low_frequency:
        fine = np.linspace(1.0, 1.1 * a_max, 2000)
        axes[1, 1].plot(fine, ibbm.loss_factor_over_mass_ratio(fine), "k:", lw=0.7, label="IBBM, Eq. 12")
    for ax in axes[0]:
        _log_axes(ax)
    axes[1, 0].axhline(0.0, color="grey", lw=0.5)
    series_labels = {LABELS[c] + suffix for c in confinements for suffix in ("", " (LIGGGHTS)")}
    for ax, panel in zip(axes.flat, "abcd"):
        ax.set_xlabel(ACCEL)
        ax.grid(True, which="both", lw=0.2)
        ax.set_title(f"({panel})", loc="left", fontsize=8)
        # each panel names its theory lines; the confinements share one legend under the panels, so
        # that no legend sits on the data
        lines = [(h, lab) for h, lab in zip(*ax.get_legend_handles_labels()) if lab not in series_labels]
        ax.legend(*zip(*lines), loc="best", frameon=True, framealpha=0.85, edgecolor="none", fontsize=6)
    for ax in axes[:, 0]:
        ax.set_ylabel(M_LABEL)
    for ax in axes[:, 1]:
        ax.set_ylabel(ETA_LABEL)
    handles = {lab: h for ax in axes.flat for h, lab in zip(*ax.get_legend_handles_labels()) if lab in series_labels}
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=min(4, len(handles)), frameon=False)
    return save(fig, out_dir, name, tight=False, formats=formats)


def fig2(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    points = study.baseline().where(frequency_hz=160.0).points()
    return accel_panels(points, out_dir, "fig2", "Fig. 2: 160 Hz (inertial regime)", low_frequency=False,
                        formats=formats)


def fig4(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    points = study.baseline().where(frequency_hz=8.0).points()
    return accel_panels(points, out_dir, "fig4", "Fig. 4: 8 Hz (quasi-static regime)", low_frequency=True,
                        formats=formats)


def nearest_run(runs: pd.DataFrame, accel_g: float, by: str = "measured_accel_g") -> pd.Series:
    """The run (native first, lowest seed, then the longest) whose A_gamma/g ``by`` (measured, or the
    target: Fig. 5's runs are those made at the paper's accelerations) is closest to ``accel_g``."""
    order = runs.assign(distance=(runs[by] - accel_g).abs(), measured=(runs["measured_accel_g"] - accel_g).abs(),
                        liggghts=runs["engine"] != "native", shorter=-runs["n_periods"])
    return order.sort_values(["distance", "measured", "liggghts", "seed", "shorter", "key"]).iloc[0]


def fig3_examples(points: pd.DataFrame) -> tuple[float, float, float]:
    """The paper's three accelerations of Fig. 3(d-f): low (2.2), the impulse crossover (6.5 in the
    paper; ours where the fraction (1)+(2) falls through 1/2) and high (12.7)."""
    cross = claims.crossing(points["measured_accel_g"], points["impulse_fraction_12"],
                            points["impulse_fraction_12_err"], level=0.5)
    return 2.2, cross.at if cross.state == "crossing" else 6.5, 12.7


def fig3(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    """As the paper's Fig. 3: (a) the box's motion over one period (its fundamental, scaled) with the quarters
    (1)-(4); (b) impulse fractions of quarters (1)+(2) and (3)+(4); (c) m/m_p of the strict 1D column with
    the impulse crossover and the zero of m; (d-f) the push on the floor against the phase at three
    accelerations, as a histogram over every analysed period with its mean."""
    sub = study.baseline().where(frequency_hz=160.0, confinement="1d", engine="native")
    points = sub.points()
    if points.empty:
        raise ValueError("fig3: no strict 1D run at 160 Hz")
    a = points["measured_accel_g"]
    fig = plt.figure(figsize=(7.0, 6.0))
    grid = fig.add_gridspec(3, 2)
    ax_a, ax_b, ax_c = (fig.add_subplot(grid[i, 0]) for i in range(3))
    # quarter (1) starts where z = A cos(psi) has psi = pi/2 (analysis.apparent.motion_phase)
    psi = 2 * np.pi * np.linspace(0, 1, 200) + np.pi / 2
    phase = np.linspace(0, 1, 200)
    ax_a.plot(phase, np.cos(psi), color="tab:red", lw=1, label="$z/A$")
    ax_a.plot(phase, -np.sin(psi), color="tab:blue", lw=1, label="$v/(A\\omega)$")
    ax_a.plot(phase, -np.cos(psi), color="k", lw=1, ls="--", label="$\\gamma/(A\\omega^2)$")
    for q in range(1, 4):
        ax_a.axvline(q / 4, color="grey", lw=0.5)
    for q in range(4):
        ax_a.text(q / 4 + 0.125, 1.12, f"({q + 1})", ha="center", fontsize=7)
    ax_a.set_xlim(0, 1)
    ax_a.set_ylim(-1.2, 2.2)  # the legend above the curves
    ax_a.set_xlabel("phase within the period")
    ax_a.set_ylabel("box motion, scaled")
    ax_a.set_title("(a) the box's motion (fundamental)", loc="left", fontsize=8)
    ax_a.legend(frameon=False, ncol=3, loc="upper center", fontsize=6)
    f12, e12 = points["impulse_fraction_12"], points["impulse_fraction_12_err"]
    ax_b.errorbar(a, f12, yerr=e12, marker="o", ms=3, lw=0.8, capsize=1.5, color="tab:blue", label="(1)+(2)")
    ax_b.errorbar(a, 1 - f12, yerr=e12, marker="s", ms=3, lw=0.8, capsize=1.5, color="tab:red", label="(3)+(4)")
    ax_b.axhline(0.5, color="grey", lw=0.5)
    ax_b.set_ylim(0.0, 1.45)  # room above the data for the legend
    ax_b.set_ylabel("fraction of the impulse of $F_p$")
    _series(ax_c, points, "1d", "m_over_mp", "native")
    ax_c.axhline(0.0, color="grey", lw=0.5)
    cross = claims.crossing(a, f12, e12, level=0.5)
    zero = claims.crossing(a, points["m_over_mp"], points["m_over_mp_err"])
    for ax in (ax_b, ax_c):
        if cross.state == "crossing":
            ax.axvline(cross.at, color="k", ls="--", lw=0.8,
                       label=f"impulse crossover {cross.at:.2f} ± {cross.err:.2f}" if ax is ax_b else None)
        if zero.state == "crossing":
            ax.axvline(zero.at, color="k", ls=":", lw=0.8,
                       label=f"m = 0 at {zero.at:.2f} ± {zero.err:.2f}" if ax is ax_c else None)
        ax.set_xlabel(ACCEL)
        ax.grid(True, lw=0.2)
        # above the data in (b), beside it in (c): neither on a curve nor on the marked accelerations
        ax.legend(frameon=False, ncol=2 if ax is ax_b else 1, loc="upper left" if ax is ax_b else "center",
                  fontsize=6)
    ax_b.set_title("(b)", loc="left", fontsize=8)
    ax_c.set_title("(c)", loc="left", fontsize=8)
    ax_c.set_ylabel(M_LABEL)
    for row, (target, panel) in enumerate(zip(fig3_examples(points), "def")):
        ax = fig.add_subplot(grid[row, 1])
        run = nearest_run(sub.runs, target)
        hist = study.extract("impulse_histogram", run)
        phase = 0.5 * (hist.phase_edges[1:] + hist.phase_edges[:-1])
        shown = np.where(hist.counts > 0, hist.counts, np.nan).T
        ax.pcolormesh(hist.phase_edges, hist.push_edges_mN_s, shown, cmap="Greys", shading="flat",
                      norm=matplotlib.colors.LogNorm(vmin=1, vmax=max(2, np.nanmax(hist.counts))), rasterized=True)
        ax.plot(phase, hist.mean_push_mN_s, "-", color="tab:red", lw=1.2, label="mean per 1/100 period")
        for q in range(1, 4):
            ax.axvline(q / 4, color="grey", lw=0.5)
        for q in range(4):
            ax.text(q / 4 + 0.125, 0.92, f"({q + 1})", transform=ax.get_xaxis_transform(), ha="center", fontsize=7)
        ax.set_ylim(hist.push_edges_mN_s[0], hist.push_edges_mN_s[-1])
        ax.set_xlim(0, 1)
        ax.set_ylabel("push $-I$ per sample (mN s)")
        ax.set_title(f"({panel}) $A_\\gamma/g$ = {run['measured_accel_g']:.2f}, seed {int(run['seed'])}, "
                     f"{int(run['n_periods'])} periods", loc="left", fontsize=8)
        if row == 0:
            ax.legend(frameon=False, loc="upper right", bbox_to_anchor=(1.0, 0.88))  # quarter (4): no data
        if row == 2:
            ax.set_xlabel("phase within the period, from the start of quarter (1)")
    fig.suptitle("Fig. 3: strict 1D at 160 Hz", fontsize=9)
    return save(fig, out_dir, "fig3", formats=formats)


def fig5(study: Study, out_dir: Path, periods: int = 6, formats: tuple[str, ...] | None = None) -> list[Path]:
    """(a-e) the floor and the bottom of the lowest sphere over the last ``periods`` periods, with the force
    of the spheres on the floor, q1d at 8 Hz; (f) m/m_p against A_gamma/g with the five points marked."""
    sub = study.baseline().where(frequency_hz=8.0, confinement="q1d")
    if sub.runs.empty:
        raise ValueError("fig5: no q1d run at 8 Hz")
    fig, axes = plt.subplots(3, 2, figsize=(7.0, 7.0))
    for ax, target, panel in zip(axes.flat, FIG5_ACCELS, "abcde"):
        run = nearest_run(sub.runs[sub.runs["engine"] == "native"] if (sub.runs["engine"] == "native").any()
                          else sub.runs, target, by="target_accel_g")
        land, config = study.extract("landing", run), study.config(run)
        s = land.per_period
        last = slice(max(0, len(land.t_s) - periods * s), len(land.t_s))
        t = land.t_s[last]
        floor_mm = 1e3 * land.floor_z_m[last]
        lowest_mm = 1e3 * (land.lowest_centre_z_m[last] - config.material.radius_m)
        check = land.periodicity()
        ax.plot(t / config.period_s, floor_mm, color="tab:red", lw=0.9, label="floor")
        ax.plot(t / config.period_s, lowest_mm, color="tab:blue", lw=0.9, label="lowest sphere (bottom)")
        force = ax.twinx()
        force.plot(t / config.period_s, -land.floor_force_N[last], color="k", lw=0.5)
        force.set_ylabel("force on the floor (N)")
        ax.set_ylabel("height (mm)")
        verdict = f"repeats after {check.periods} T" if check.periodic else "not periodic"
        ax.set_title(f"({panel}) $A_\\gamma/g$ = {run['measured_accel_g']:.2f}: {verdict} "
                     f"(mismatch {check.mismatch:.2g})", loc="left", fontsize=8)
        ax.set_xlabel("time / T")
        if panel == "a":
            # one legend for the five panels, above them, where it covers no trajectory
            handles = [*ax.get_lines()[:2], *force.get_lines()[:1]]
            fig.legend(handles, ["floor", "lowest sphere (bottom)", "force of the spheres on the floor"],
                       loc="upper center", bbox_to_anchor=(0.5, 0.965), ncol=3, frameon=False)
    ax = axes[2, 1]
    wide = study.baseline().where(frequency_hz=8.0, confinement="q1d")
    points = wide.points()
    _series(ax, points, "q1d", "m_over_mp", "native")
    _series(ax, points, "q1d", "m_over_mp", "liggghts")
    grid = np.linspace(1.0, max(12.0, float(points["measured_accel_g"].max())), 300)
    ax.plot(grid, 1 / grid, "k-", lw=0.7, label="$(A_\\gamma/g)^{-1}$")
    for target, panel in zip(FIG5_ACCELS, "abcde"):
        near = points.iloc[(points["measured_accel_g"] - target).abs().argsort()[:1]]
        ax.annotate(panel, (float(near["measured_accel_g"].iloc[0]), float(near["m_over_mp"].iloc[0])),
                    xytext=(0, 10), textcoords="offset points", ha="center", fontsize=7,
                    arrowprops=dict(arrowstyle="->", lw=0.5))
    ax.set_xlabel(ACCEL)
    ax.set_ylabel(M_LABEL)
    ax.set_title("(f) quasi-1D, 8 Hz", loc="left", fontsize=8)
    ax.grid(True, lw=0.2)
    ax.legend(frameon=False, fontsize=6)
    fig.suptitle("Fig. 5: quasi-1D at 8 Hz, the floor and the lowest sphere", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return save(fig, out_dir, "fig5", tight=False, formats=formats)


def _natural(label: str) -> tuple:
    """Sort key of variant labels by their numbers: 'particles 5' before 'particles 10'."""
    return tuple((0, float(part), "") if part.replace(".", "", 1).isdigit() else (1, 0.0, part)
                 for part in label.replace("x", " ").replace(",", " ").split())


def sensitivity(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    """m/m_p of the strict 1D column at 160 Hz against A_gamma/g, one panel per model choice, each with
    the paper's model beside the variants."""
    sub = study.where(frequency_hz=160.0, confinement="1d", engine="native")
    points = sub.points()
    knobs = sorted({knob(v) for v in points["variant"]} - {"paper"})
    if not knobs:
        raise ValueError("sensitivity: no 1D run at 160 Hz departs from the paper's model")
    base = points[points["variant"] == ""]
    cols = 2
    rows = math.ceil(len(knobs) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(7.0, 2.4 * rows), squeeze=False)
    for ax, name in zip(axes.flat, knobs):
        ax.errorbar(base["measured_accel_g"], base["m_over_mp"], yerr=base["m_over_mp_err"], color="k", marker="o",
                    ms=3, lw=0.9, capsize=1.5, label="paper's model")
        variants = points[points["variant"].map(knob) == name].groupby("variant")
        for i, (label, rows_v) in enumerate(sorted(variants, key=lambda item: _natural(item[0]))):
            ax.errorbar(rows_v["measured_accel_g"], rows_v["m_over_mp"], yerr=rows_v["m_over_mp_err"],
                        marker="sdv^<>"[i % 6], ms=3, lw=0.8, capsize=1.5, label=label)
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_xlabel(ACCEL)
        ax.set_ylabel(M_LABEL)
        ax.set_title(name, loc="left", fontsize=8)
        ax.grid(True, lw=0.2)
        ax.legend(frameon=False, fontsize=6)
    for ax in list(axes.flat)[len(knobs):]:
        ax.axis("off")
    fig.suptitle("What moves the zero of m: strict 1D at 160 Hz", fontsize=9)
    return save(fig, out_dir, "sensitivity", formats=formats)


def frequency_response(study: Study, out_dir: Path, min_frequencies: int = 2,
                       formats: tuple[str, ...] | None = None) -> list[Path]:
    """m/m_p and eta/(m_p/M) against the drive frequency f and against f/f_0, one series per confinement
    and target acceleration, with the primary's resonance f_0 = sqrt(K/M)/2 pi marked and the
    quasi-static (f < f_0) and inertial (f > f_0) regimes of sections 5-6 labelled."""
    runs = study.runs
    points = study.points()
    damper = ["confinement", "variant", "target_accel_g", "engine"]
    counts = points.groupby(damper)["frequency_hz"].nunique()
    swept = counts[counts >= min_frequencies]
    if swept.empty:
        raise ValueError(f"frequency_response: no damper was run at {min_frequencies} or more frequencies")
    fig, axes = plt.subplots(2, 2, figsize=(7.0, 5.5))
    resonances = set()
    variants = sorted({key[1] for key in swept.index})
    # one damper: its description goes under the title; several: each series says which it is
    named = len(variants) > 1
    for (conf, variant, accel, engine), _ in swept.items():
        rows = points[(points["confinement"] == conf) & (points["variant"] == variant)
                      & (points["target_accel_g"] == accel) & (points["engine"] == engine)].sort_values("frequency_hz")
        # f_0 of this damper's primary system (a variant may have its own M and K)
        where = runs[(runs["confinement"] == conf) & (runs["variant"] == variant)]
        f0 = study.config(where.iloc[0]).primary.natural_frequency_hz
        resonances.add(round(f0, 6))
        label = (f"{LABELS[conf]}, {accel:g} g" + (f" ({textwrap.shorten(variant, 40)})" if named and variant else "")
                 + ("" if engine == "native" else " (LIGGGHTS)"))
        for col, (ax_f, ax_r) in (("m_over_mp", axes[:, 0]), ("eta_over_mass_ratio", axes[:, 1])):
            for ax, x in ((ax_f, rows["frequency_hz"]), (ax_r, rows["frequency_hz"] / f0)):
                ax.errorbar(x, rows[col], yerr=rows[f"{col}_err"], marker=MARKERS[conf], color=COLOURS[conf],
                            mfc=COLOURS[conf] if engine == "native" else "white", ms=4, lw=0.8, capsize=1.5,
                            label=label)
    for ax in axes[0]:
        for f0 in resonances:
            ax.axvline(f0, color="k", ls="--", lw=0.7)
        ax.set_xlabel("drive frequency f (Hz)")
    for ax in axes[1]:
        ax.axvline(1.0, color="k", ls="--", lw=0.7)
        ax.set_xlabel("$f/f_0$")
    for ax, (col, name) in zip(axes.flat, (("m", M_LABEL), ("eta", ETA_LABEL), ("m", M_LABEL), ("eta", ETA_LABEL))):
        ax.set_xscale("log")
        ax.set_ylabel(name)
        ax.grid(True, which="both", lw=0.2)
        ax.axhline(0.0, color="grey", lw=0.5)
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.3 * (high - low))  # room for the regime labels above the data
        ax.text(0.02, 0.97, "quasi-static\n$f < f_0$", transform=ax.transAxes, fontsize=7, va="top")
        ax.text(0.98, 0.97, "inertial\n$f > f_0$", transform=ax.transAxes, fontsize=7, va="top", ha="right")
    for f0 in resonances:
        axes[0, 0].text(f0, 0.8, f" $f_0$ = {f0:.2f} Hz", transform=axes[0, 0].get_xaxis_transform(), fontsize=7,
                        va="top")
    axes[0, 0].legend(frameon=False, fontsize=6, loc="lower right")
    for ax, panel in zip(axes.flat, "abcd"):
        ax.set_title(f"({panel})", loc="left", fontsize=8)
    title = "Frequency response: the primary's resonance $f_0$ parts the two regimes"
    if not named and variants[0]:
        title += "\n" + textwrap.fill(f"the paper's model but {variants[0]}", 110)
    fig.suptitle(title, fontsize=8 if not named and variants[0] else 9)
    return save(fig, out_dir, "frequency_response", formats=formats)
