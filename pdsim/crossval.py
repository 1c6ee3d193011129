"""Cross-validation: the same configuration through both engines, side by side.

The dynamics of many spheres is chaotic, so the two engines' trajectories part
after a few impacts and only the statistics can be compared: A_gamma/g, m/m_p
(Eq. 11) and eta/(m_p/M) (Eq. 8), each with the standard error over blocks of
periods that :func:`pdsim.analysis.analyse` reports. Two values agree when

    |a - b| <= max(SIGMAS * sqrt(err_a^2 + err_b^2), REL_FLOOR * |mean|, ABS_FLOOR)

The floors matter only where a run is (nearly) periodic and its block error
vanishes: there the engines differ by the one-ulp differences of their
arithmetic carried through a finite transient, not by noise.

``pdsim crossval`` is registered into the main parser by :func:`register`.
Exit status 0: every quantity agrees; 6: some disagree; otherwise as ``pdsim run``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import analysis, fourier
from .config import CONFINEMENTS, DRIVES, RunConfig
from .rundir import RunDir, write_json
from .timeseries import TimeSeries

SIGMAS = 3.0
"""Agreement within this many combined block standard errors."""
REL_FLOOR = 0.01
"""...or within this fraction of the mean of the two values..."""
ABS_FLOOR = 0.005
"""...or within this absolute difference (m/m_p and eta/(m_p/M) are of order 0.1-1)."""

ENGINE_NAMES = ("liggghts", "native")
EXIT_DISAGREE = 6


@dataclass(frozen=True)
class Row:
    """One quantity of both engines."""

    quantity: str
    liggghts: float
    liggghts_err: float
    native: float
    native_err: float

    @property
    def difference(self) -> float:
        return self.native - self.liggghts

    @property
    def tolerance(self) -> float:
        combined = math.hypot(_finite(self.liggghts_err), _finite(self.native_err))
        mean = 0.5 * abs(self.liggghts + self.native)
        return max(SIGMAS * combined, REL_FLOOR * mean, ABS_FLOOR)

    @property
    def agree(self) -> bool:
        return bool(math.isfinite(self.difference) and abs(self.difference) <= self.tolerance)

    def to_dict(self) -> dict:
        out = asdict(self)
        out.update(difference=self.difference, tolerance=self.tolerance, agree=self.agree)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def _finite(value: float) -> float:
    return value if math.isfinite(value) else 0.0


def accel_g_error(series: TimeSeries, config: RunConfig) -> float:
    """Standard error of A_gamma/g over the same blocks of periods the analysis uses for m and eta."""
    rows = analysis.analysed_indices(series, config.transient, config.periods)
    blocks = np.array_split(rows.reshape(config.periods, series.samples_per_period), config.blocks)
    values = np.array([
        fourier.amplitude(analysis.fundamentals(series, b.ravel(), config.omega_rad_s).accel)
        for b in blocks
    ]) / config.primary.gravity_m_s2
    return float(values.std(ddof=1) / math.sqrt(values.size)) if values.size > 1 else float("nan")


def compare(results: dict, accel_errors: dict) -> list[Row]:
    """Rows for A_gamma/g, m/m_p and eta/(m_p/M) from the two engines' :class:`~pdsim.analysis.Result`."""
    lig, nat = results["liggghts"], results["native"]
    return [
        Row("A_gamma/g", lig.accel_g, accel_errors["liggghts"], nat.accel_g, accel_errors["native"]),
        Row("m/m_p", lig.m_over_mp, lig.m_over_mp_err, nat.m_over_mp, nat.m_over_mp_err),
        Row("eta/(m_p/M)", lig.eta_over_mass_ratio, lig.eta_over_mass_ratio_err,
            nat.eta_over_mass_ratio, nat.eta_over_mass_ratio_err),
    ]


def _one(config: RunConfig, engine: str, workdir: Path):
    from .run import simulate

    run_config = config.replace(engine=engine)
    result = simulate(run_config, workdir / engine)
    series = TimeSeries.load(RunDir(workdir / engine).timeseries)
    error = accel_g_error(series, run_config) if result.valid else float("nan")
    return result, error


def run_both(config: RunConfig, workdir: Path) -> tuple[dict, dict]:
    """Both engines on ``config`` at once (LIGGGHTS is a subprocess, the native kernel drops the GIL).

    Returns ({engine: Result}, {engine: A_gamma/g standard error}); the run
    directories are ``workdir/liggghts`` and ``workdir/native``.
    """
    from .liggghts import binary

    binary()  # fail before starting anything if LIGGGHTS is missing
    workdir = Path(workdir)
    with ThreadPoolExecutor(max_workers=len(ENGINE_NAMES)) as pool:
        futures = {name: pool.submit(_one, config, name, workdir) for name in ENGINE_NAMES}
        done = {name: future.result() for name, future in futures.items()}
    return {n: r for n, (r, _) in done.items()}, {n: e for n, (_, e) in done.items()}


def report(config: RunConfig, results: dict, rows: list[Row]) -> dict:
    """The JSON record of one cross-validation."""
    return {
        "config": config.to_dict(),
        "criterion": {"sigmas": SIGMAS, "rel_floor": REL_FLOOR, "abs_floor": ABS_FLOOR},
        "rows": [row.to_dict() for row in rows],
        "agree": all(row.agree for row in rows),
        "results": {name: result.to_dict() for name, result in results.items()},
    }


def table(config: RunConfig, results: dict, rows: list[Row]) -> str:
    lig, nat = results["liggghts"], results["native"]
    lines = [
        f"crossval {config.confinement} {config.drive}, f = {config.frequency_hz:g} Hz, target A_gamma/g = "
        f"{config.target_accel_g:.3g}, {config.n_particles} spheres, {config.periods} periods after "
        f"{config.transient}, dt = {config.dt_s:.4g} s",
        f"  {'quantity':<12} {'liggghts':>20} {'native':>20} {'native-liggghts':>16} {'tolerance':>10}  agree",
    ]
    for row in rows:
        lines.append(
            f"  {row.quantity:<12} {row.liggghts:>9.4f} ± {_finite(row.liggghts_err):<8.2g} "
            f"{row.native:>9.4f} ± {_finite(row.native_err):<8.2g} {row.difference:>+16.2g} {row.tolerance:>10.2g}  "
            f"{'yes' if row.agree else 'NO'}"
        )
    for name, result in (("liggghts", lig), ("native", nat)):
        if not result.valid:
            lines.append(f"  {name}: INVALID ({result.invalid_reason})")
    lines.append(
        f"  wall time: liggghts {lig.wall_s:.1f} s, native {nat.wall_s:.1f} s; tolerance = max({SIGMAS:g} "
        f"combined block errors, {REL_FLOOR:.0%} of the value, {ABS_FLOOR:g})"
    )
    lines.append("  AGREE" if all(row.agree for row in rows) else "  DISAGREE")
    return "\n".join(lines)


def cmd_crossval(args: argparse.Namespace) -> int:
    config = RunConfig(
        confinement=args.confinement,
        frequency_hz=args.frequency,
        accel_g=args.accel,
        periods=args.periods,
        transient=args.transient,
        particles=args.particles,
        drive=args.drive,
        dt=args.dt,
        samples_per_period=args.samples_per_period,
        blocks=args.blocks,
        seed=args.seed,
    )
    for text in config.warnings():
        print(f"warning: {text}", file=sys.stderr)
    workdir = Path(args.workdir) if args.workdir else Path("runs") / time.strftime(
        f"crossval-{config.confinement}-{config.frequency_hz:g}hz-%Y%m%d-%H%M%S"
    )
    results, accel_errors = run_both(config, workdir)
    rows = compare(results, accel_errors)
    record = report(config, results, rows)
    write_json(workdir / "crossval.json", record)
    print(table(config, results, rows))
    if args.json:
        print(json.dumps(record, sort_keys=True))
    return 0 if record["agree"] else EXIT_DISAGREE


def register(subparsers) -> None:
    """Add ``pdsim crossval`` to the main parser's subcommands."""
    from .cli import _dt

    p = subparsers.add_parser("crossval", help="one configuration through both engines, compared")
    p.add_argument("--confinement", default="1d", choices=list(CONFINEMENTS), help="default 1d")
    p.add_argument("--frequency", type=float, default=160.0, help="drive frequency f, Hz (default 160)")
    p.add_argument("--accel", type=float, default=3.4, help="target A_gamma/g (default 3.4)")
    p.add_argument("--periods", type=int, default=50, help="periods analysed (default 50)")
    p.add_argument("--transient", type=int, default=20, help="periods discarded first (default 20)")
    p.add_argument("--particles", type=int, default=None, help="number of spheres (default: 15 or 250)")
    p.add_argument("--drive", choices=DRIVES, default="coupled")
    p.add_argument("--dt", type=_dt, default="auto", help="'paper', 'auto' (default) or seconds")
    p.add_argument("--samples-per-period", type=int, default=200)
    p.add_argument("--blocks", type=int, default=10, help="blocks of periods for the uncertainties")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--workdir", help="directory for both runs (default runs/crossval-<confinement>-<f>hz-<time>)")
    p.add_argument("--json", action="store_true", help="print the comparison as one JSON line last")
    p.set_defaults(func=cmd_crossval)
