"""The predicted frequency response as a figure: the primary alone, with the grains as a rigid mass, and
with the damper (each fixed point, its band; unstable branches dashed)."""

from __future__ import annotations

from pathlib import Path


def draw(table, primary, excitation: str, level: float, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    g = primary.gravity_m_s2
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    first = table.drop_duplicates("frequency_hz")
    f = first["frequency_hz"].to_numpy()
    w2 = (2 * np.pi * f) ** 2
    ax.plot(f, first["undamped_z_m"] * w2 / g, color="0.6", lw=1, label="without the damper")
    ax.plot(f, first["rigid_z_m"] * w2 / g, color="0.3", lw=1, ls=":", label="grains as a rigid mass")
    found = table.dropna(subset=["accel_g"])
    for stable, style in ((True, "o"), (False, "x")):
        part = found[found["stable"] == stable]
        if len(part):
            # the band is the draws' own fixed points: on a skewed posterior the mean's may lie outside it
            below = np.clip(part["accel_g"] - part["accel_lo_g"], 0.0, None)
            above = np.clip(part["accel_hi_g"] - part["accel_g"], 0.0, None)
            ax.errorbar(part["frequency_hz"], part["accel_g"], yerr=[below, above],
                        fmt=style, ms=3, lw=0.8, color="C0" if stable else "C3",
                        label="with the damper (band: 16-84 % of the surfaces' draws)" if stable
                        else "with the damper, unstable branch")
    what = f"base amplitude {level * 1e3:.3g} mm" if excitation == "base" else f"force {level:.3g} N"
    carrier = _carrier(primary)
    ax.set_title(f"Predicted response, {what}; {carrier}", fontsize=9)
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("A_γ/g of the primary" if hasattr(primary, "mass_kg") else "A_γ/g at the damper's point")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def draw_check(curves: dict, measured, primary, out: Path, peaks=None, excitation: str = "base") -> Path:
    """Each base amplitude's (or force's) predicted response (stable fixed points and band) and its direct runs; on
    the right the resonance close up, linear, with the predicted peaks between the sampled frequencies
    (``peaks``: :func:`pdsim.design.check.peaks`) and their errors."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pdsim.design.levels import LEVELS, level_label

    column = LEVELS[excitation]
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.4), gridspec_kw={"width_ratios": [3, 2]})
    for ax in axes:
        for k, (u, table) in enumerate(curves.items()):
            colour = f"C{k}"
            found = table.dropna(subset=["accel_g"])
            stable = found[found["stable"]]
            ax.fill_between(stable["frequency_hz"], stable["accel_lo_g"], stable["accel_hi_g"], color=colour,
                            alpha=0.2, lw=0)
            ax.plot(stable["frequency_hz"], stable["accel_g"], ".", ms=3, color=colour,
                    label=f"predicted, {level_label(excitation, u)}")
            unstable = found[~found["stable"]]
            if len(unstable):
                ax.plot(unstable["frequency_hz"], unstable["accel_g"], "x", ms=3, color=colour)
            runs = measured[measured[column] == u]
            ax.errorbar(runs["frequency_hz"], runs["measured_accel_g"], yerr=runs["measured_accel_g_err"], fmt="o",
                        mfc="none", color=colour, ms=5, label=f"direct simulation, {level_label(excitation, u)}")
            top = None if peaks is None else peaks[peaks[column] == u]
            if top is not None and len(top) and math.isfinite(top["between_peak_z_m"].iloc[0]):
                t = top.iloc[0]
                w2 = (2 * math.pi * t["between_peak_hz"]) ** 2 / primary.gravity_m_s2
                ax.errorbar([t["between_peak_hz"]], [t["between_peak_z_m"] * w2], xerr=[t["between_peak_hz_err"]],
                            yerr=[t["between_peak_z_err_m"] * w2], fmt="*", ms=9, color=colour, mec="k", mew=0.5,
                            label=f"predicted peak, {level_label(excitation, u)}")
        ax.set_xlabel("f (Hz)")
        ax.set_ylabel("A_γ/g at the damper's point" if getattr(primary, "label", None) else "A_γ/g of the primary")
    axes[0].set_yscale("log")
    axes[0].set_title(f"Predicted against simulated response; {_carrier(primary)}", fontsize=9)
    axes[0].legend(fontsize=7)
    peak_f = measured.loc[measured.groupby(column)["measured_accel_g"].idxmax(), "frequency_hz"]
    axes[1].set_xlim(0.94 * peak_f.min(), 1.06 * peak_f.max())
    axes[1].set_ylim(bottom=0)
    axes[1].set_title("the resonance, close up", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def draw_tradeoff(table, objective: str, top, out: Path) -> Path:
    """Every design's objective (with its error over the seeds) against the mass of its grains."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.errorbar(table["mp_kg"] * 1e3, table[objective], yerr=table[objective + "_err"], fmt="o", ms=4,
                color="C0", label="designs tried")
    ax.errorbar([top["mp_kg"] * 1e3], [top[objective]], yerr=[top[objective + "_err"]], fmt="*", ms=12,
                color="C3", label="best")
    ax.set_xlabel("mass of the grains m_p (g)")
    ax.set_ylabel(objective)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def _carrier(primary) -> str:
    """What carries the damper, in a title: a structure's modes, or the primary's M and K."""
    return getattr(primary, "label", None) or f"M = {primary.mass_kg:.3g} kg, K = {primary.stiffness_N_m:.4g} N/m"


def draw_adaptive(surface, record: dict, structure, target, out: Path) -> Path:
    """An adaptive fit's picture: each surface over its region with the points each round chose and the
    response's fixed points (the A_gamma/g the structure moves with at each frequency); and the peak's
    relative error against the runs spent, with the target."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from pdsim.design import response
    from pdsim.design.surrogate import QUANTITIES

    region = record["region"]
    a = np.geomspace(*region["accel_g"], 60)
    f = np.linspace(*region["frequency_hz"], 50)
    aa, ff = np.meshgrid(a, f)
    inside = surface.inside(aa.ravel(), ff.ravel())
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.2))
    track_f, track_a = [], []
    for fq in np.linspace(*target.band_hz, 41):
        grid = response.searched(surface, fq)
        for root, stable in response.fixed_points(surface, structure, fq, grid, *response.means(surface, grid, fq),
                                                  target.level, target.excitation):
            if stable:
                track_f.append(fq)
                track_a.append(root)
    rounds = record["rounds"]
    colours = plt.cm.viridis(np.linspace(0, 1, max(2, len(rounds))))
    for ax, (q, name) in zip(axes[:2], QUANTITIES.items()):
        values = np.full(aa.size, np.nan)
        values[inside] = surface.predict(q, aa.ravel()[inside], ff.ravel()[inside], std=False)
        mesh = ax.pcolormesh(ff, aa, values.reshape(aa.shape), shading="auto", cmap="coolwarm")
        fig.colorbar(mesh, ax=ax, label=name)
        for k, r in enumerate(rounds):
            pts = r["points"]
            ax.scatter([p["frequency_hz"] for p in pts], [p.get("accel_g", p.get("expected_accel_g")) for p in pts],
                       s=22, color=colours[k],
                       edgecolor="k", lw=0.5, label="initial design" if k == 0 else ("the rounds' points"
                                                                                  if k == 1 else None), zorder=3)
        ax.plot(track_f, track_a, "k.", ms=2, label="the response's stable fixed points")
        ax.scatter(surface.frequency_hz, surface.accel_g, s=4, color="w", zorder=4, label="measured A_γ of the points")
        ax.set_yscale("log")
        ax.set_xlabel("f (Hz)")
        ax.set_ylabel("A_γ/g")
        ax.set_title(f"{name}, {surface.made.get('runs', '?')} runs", fontsize=9)
    axes[0].legend(fontsize=6, loc="upper left")
    runs = [r.get("runs") for r in rounds if r.get("peak_error") is not None]
    errors = [r["peak_error"] for r in rounds if r.get("peak_error") is not None]
    axes[2].plot(runs, errors, "o-", color="C0", label="adaptive: the peak's relative error")
    axes[2].axhline(target.peak_error, color="C3", ls="--", lw=1, label="target")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("runs spent")
    axes[2].set_ylabel("relative error of the predicted peak")
    what = f"U = {target.level * 1e3:.3g} mm" if target.excitation == "base" else f"F = {target.level:.3g} N"
    axes[2].set_title(f"peak in {target.band_hz[0]:g}-{target.band_hz[1]:g} Hz at {what}: "
                      f"{record['stop']['reason']}", fontsize=9)
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return Path(out)
