"""Pictures of a run: the last periods of z, gamma, F and F_p."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pdsim.rundir.timeseries import TimeSeries


FORMATS = (".png", ".pdf", ".svg")


def target(path) -> Path:
    """Where a plot asked for as ``path`` goes: a PNG unless it names another format matplotlib writes."""
    path = Path(path)
    return path if path.suffix.lower() in FORMATS else path.with_name(path.name + ".png")


def last_periods(series: TimeSeries, path: Path, periods: int = 4, title: str = "") -> Path:
    """Four stacked panels over the last ``periods`` periods; window means drawn as steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(len(series), periods * series.samples_per_period)
    f = {name: column[-n:] for name, column in series.columns.items()}
    t_ms = f["t_s"] * 1e3
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    panels = [("z_m", 1e3, "z (mm)"), ("gamma_m_s2", 1.0, "γ (m/s²)"), ("F_N", 1.0, "F (N), Eq. 2")]
    for ax, (name, scale, label) in zip(axes, panels):
        y = f[name] * scale
        if name in series.window_columns:
            ax.step(t_ms, y, where="pre", lw=0.8)
        else:
            ax.plot(t_ms, y, lw=0.8)
        ax.set_ylabel(label)
    axes[0].lines[0].set_label("floor")
    if np.isfinite(f["z_low_m"]).any():
        bottom = f["z_low_m"] - series.meta.get("radius_m", 0.0)
        axes[0].plot(t_ms, bottom * 1e3, lw=0.8, label="bottom of the lowest sphere")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[3].step(t_ms, f["fp_floor_N"], where="pre", lw=0.8, label="floor")
    axes[3].step(t_ms, f["fp_wall_N"], where="pre", lw=0.8, label="lateral walls")
    axes[3].set_ylabel("F_p (N)")
    axes[3].legend(loc="lower right", fontsize=8)
    axes[3].set_xlabel("t (ms)")
    if title:
        axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    path = target(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
