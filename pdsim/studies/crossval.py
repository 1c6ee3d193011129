"""Cross-validation: the same configuration through both engines, side by side.

The dynamics of many spheres is chaotic, so the two engines' trajectories part
after a few impacts and only the statistics can be compared: A_gamma/g, m/m_p
(Eq. 11) and eta/(m_p/M) (Eq. 8), each with the standard error over blocks of
periods that :func:`pdsim.analysis.apparent.analyse` reports. Two values agree when

    |a - b| <= max(SIGMAS * sqrt(err_a^2 + err_b^2), REL_FLOOR * |mean|, ABS_FLOOR)

The floors matter only where a run is (nearly) periodic and its block error
vanishes: there the engines differ by the one-ulp differences of their
arithmetic carried through a finite transient, not by noise. With
``--seeds N`` each engine runs N times from differently jittered lattices and
the spread between those runs enters the errors (see :func:`estimates`).

The command ``pdsim crossval`` is :mod:`pdsim.cli.crossval`.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path

from pdsim import engines
from pdsim.analysis import pooling
from pdsim.model.config import RunConfig
from pdsim.errors import ConfigError
from pdsim.run import replicas
from pdsim.rundir.layout import RunDir, claim_directory
from pdsim.model import drive, timestep

SIGMAS = 3.0
"""Agreement within this many combined block standard errors."""
REL_FLOOR = 0.01
"""...or within this fraction of the mean of the two values..."""
ABS_FLOOR = 0.005
"""...or within this absolute difference (m/m_p and eta/(m_p/M) are of order 0.1-1)."""

RECORD = "crossval.json"
"""The comparison, written last: its presence marks a finished cross-validation."""

DEFAULT_PAIR = engines.names()[:2]
"""The pair compared unless told otherwise: the reference engine (the registry lists it first) and the next."""


@dataclass(frozen=True)
class Row:
    """One quantity of both engines."""

    quantity: str
    reference: float
    reference_err: float
    other: float
    other_err: float

    @property
    def difference(self) -> float:
        return self.other - self.reference

    @property
    def tolerance(self) -> float:
        combined = math.hypot(_finite(self.reference_err), _finite(self.other_err))
        mean = 0.5 * abs(self.reference + self.other)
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


QUANTITIES = ("A_gamma/g", "m/m_p", "eta/(m_p/M)")


def estimates(results: list, accel_errors: list) -> dict:
    """{quantity: (value, standard error)} of one engine over its runs (one per seed).

    By the one pooling rule (:func:`pdsim.analysis.pooling.point`): one run, its value and error; several,
    the pooled seeds' mean and the larger of the pooled errors and the (widened) standard error of their
    spread; in a 250-sphere bed that spread can be several block
    errors (slow changes of the bed outlast a block of periods).
    """
    records = [{"A_gamma/g": r.measured_accel_g, "A_gamma/g_err": accel_err,
                "m/m_p": r.m_over_mp, "m/m_p_err": r.m_over_mp_err,
                "eta/(m_p/M)": r.eta_over_mass_ratio, "eta/(m_p/M)_err": r.eta_over_mass_ratio_err,
                **{k: getattr(r, k) for k in ("valid", "converged", "equilibration_period", "transient_periods")}}
               for r, accel_err in zip(results, accel_errors)]
    pooled = pooling.point(records, QUANTITIES)  # the one pooling rule
    nan = float("nan")
    return {name: (pooled[name].mean, pooled[name].error) if name in pooled else (nan, nan) for name in QUANTITIES}


def compare(results: dict, accel_errors: dict, names: tuple[str, str] = DEFAULT_PAIR) -> list[Row]:
    """Rows for A_gamma/g, m/m_p and eta/(m_p/M) from the two engines' lists of
    :class:`~pdsim.analysis.result.Result` (one per seed) and A_gamma/g block errors; ``names``: reference first."""
    ref = estimates(results[names[0]], accel_errors[names[0]])
    other = estimates(results[names[1]], accel_errors[names[1]])
    return [Row(q, *ref[q], *other[q]) for q in QUANTITIES]


class Cancelled(BaseException):
    """A crossval run stopped because the user interrupted the command (not a failure of the run)."""


class Interrupted(BaseException):
    """The cross-validation was interrupted; ``finished`` lists (engine, seed, Result) of the runs that ended."""

    def __init__(self, cause: BaseException, finished: list):
        self.cause = cause
        self.finished = finished
        super().__init__(str(cause))


class _Watch:
    """A progress callback that stops its run once ``stop`` is set (the native engine calls it per chunk)."""

    def __init__(self, stop: threading.Event):
        self.stop = stop

    def __call__(self, done: int, total: int, elapsed_s: float) -> None:
        if self.stop.is_set():
            raise Cancelled("interrupted")


def _one(config: RunConfig, engine: str, workdir: Path, stop: threading.Event | None = None,
         overwrite: bool = False, finished: list | None = None):
    from pdsim.run import simulate

    run_config = config.replace(engine=engine)
    result = simulate(run_config, workdir / engine, progress=_Watch(stop) if stop else None, overwrite=overwrite)
    if finished is not None:
        finished.append((engine, run_config.seed, result))
    return result, result.measured_accel_g_err if result.valid else float("nan")


def _seeds(config: RunConfig, engine: str, workdir: Path, seeds: int, **kwargs):
    return [_one(c, engine, d, **kwargs) for c, d in replicas(config, workdir, seeds)]


def run_both(config: RunConfig, workdir: Path, seeds: int = 1, names: tuple[str, str] = DEFAULT_PAIR,
             overwrite: bool = False) -> tuple[dict, dict]:
    """Both engines on ``config`` at once (LIGGGHTS is a subprocess, the native kernel drops the GIL).

    ``seeds`` > 1 repeats each engine with seeds config.seed, config.seed + 1, ...
    (the jitter of the initial lattice). Returns ({engine: [Result]},
    {engine: [A_gamma/g standard error]}); the run directories are
    ``workdir/<engine>``, or ``workdir/seed<k>/<engine>`` for several seeds.

    An interrupt (Ctrl-C, SIGTERM) stops every run within a second or two: the LIGGGHTS
    processes at once, the native kernel at its next chunk; :class:`Interrupted` then says
    which runs had finished.
    """
    if seeds < 1:
        raise ConfigError("seeds", f"must be at least 1, got {seeds}")
    for name in names:
        engines.get(name).check()  # fail before starting anything if an engine is missing
    workdir = Path(workdir)
    claim_directory(workdir, RECORD, overwrite, (RECORD,))
    for _, directory in replicas(config, workdir, seeds):
        for name in names:  # refuse a finished run before any starts
            RunDir(directory / name).claim(overwrite)
    stop, finished = threading.Event(), []
    pool = ThreadPoolExecutor(max_workers=len(names))
    try:
        futures = {name: pool.submit(_seeds, config, name, workdir, seeds, stop=stop, overwrite=overwrite,
                                     finished=finished) for name in names}
        wait(list(futures.values()))
        done = {name: future.result() for name, future in futures.items()}
    except BaseException as err:
        stop.set()
        for name in names:
            engines.get(name).stop_all()
        pool.shutdown(wait=True, cancel_futures=True)
        if isinstance(err, Exception):
            raise
        raise Interrupted(err, list(finished)) from None
    pool.shutdown()
    return ({n: [r for r, _ in runs] for n, runs in done.items()},
            {n: [e for _, e in runs] for n, runs in done.items()})


def report(config: RunConfig, results: dict, rows: list[Row]) -> dict:
    """The JSON record of one cross-validation."""
    return {
        "config": config.to_dict(),
        "criterion": {"sigmas": SIGMAS, "rel_floor": REL_FLOOR, "abs_floor": ABS_FLOOR},
        "rows": [row.to_dict() for row in rows],
        "agree": all(row.agree for row in rows),
        "results": {name: [result.to_dict() for result in runs] for name, runs in results.items()},
    }


def table(config: RunConfig, results: dict, rows: list[Row]) -> str:
    names = tuple(results)
    seeds = len(results[names[1]])
    lines = [
        f"crossval {config.confinement} {config.drive}, f = {config.frequency_hz:g} Hz, target A_gamma/g = "
        f"{drive.target_accel_g(config):.3g}, {config.n_particles} spheres, {config.periods} periods after "
        f"{config.transient}, dt = {timestep.time_grid(config).dt_s:.4g} s" + (f", {seeds} seeds from {config.seed}" if seeds > 1 else ""),
        f"  {'quantity':<12} {names[0]:>20} {names[1]:>20} {names[1] + '-' + names[0]:>16} {'tolerance':>10}  agree",
    ]
    for row in rows:
        lines.append(
            f"  {row.quantity:<12} {row.reference:>9.4f} ± {_finite(row.reference_err):<8.2g} "
            f"{row.other:>9.4f} ± {_finite(row.other_err):<8.2g} {row.difference:>+16.2g} {row.tolerance:>10.2g}  "
            f"{'yes' if row.agree else 'NO'}"
        )
    for name in names:
        for result in results[name]:
            if not result.valid:
                lines.append(f"  {name}: INVALID ({result.invalid_reason}) in {result.workdir}")
    walls = ", ".join(f"{name} {sum(r.wall_s for r in results[name]):.1f} s" for name in names)
    lines.append(
        f"  wall time: {walls}; tolerance = max({SIGMAS:g} "
        f"combined standard errors, {REL_FLOOR:.0%} of the value, {ABS_FLOOR:g})"
    )
    lines.append("  AGREE" if all(row.agree for row in rows) else "  DISAGREE")
    return "\n".join(lines)
