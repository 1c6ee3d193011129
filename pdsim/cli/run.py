"""``pdsim run``: one configuration, one or several seeds, m and eta with their errors."""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path

from pdsim.cli.common import EXIT_INVALID, emit_json, human, long_lived, say, whole, writable_file
from pdsim.errors import ConfigError

log = logging.getLogger("pdsim")



def configure(parser: argparse.ArgumentParser) -> None:
    from pdsim.cli.options import add_config_arguments

    add_config_arguments(parser)
    parser.add_argument("--workdir", help="run directory (default runs/<confinement>-<f>hz-<time>)")
    parser.add_argument("--overwrite", action="store_true", help="replace a finished run in --workdir")
    parser.add_argument("--seeds", type=seeds_count, default=1, help="independent replicas with consecutive seeds "
                        "(from --seed), in --workdir/seed<k>; prints each and their combination (default 1). 'auto' "
                        "with --target-error X: add seeds (at least 4, each run of --periods) until the pooled error "
                        "of m/m_p, the larger of the seed spread's and the runs' own, is at most X. Without 'auto', "
                        "--target-error stops one run on its own error: honest in strict 1D, too small in q1d, q2d "
                        "and 3d, where a bed keeps its packing for longer than a run (docs/statistics.md)")
    parser.add_argument("--max-seeds", type=whole, default=None, help="cap on the seeds of --seeds auto (default 16)")
    parser.add_argument("--json", action="store_true", help="write the result as JSON to stdout, and "
                        "everything else to stderr")
    parser.add_argument("--plot", help="write a PNG of the last periods of z, gamma, F, F_p")
    parser.add_argument("--dump-every", type=whole, metavar="SAMPLES", help="write the spheres and the box every "
                        "SAMPLES samples of the drive (samples_per_period of them per period) into WORKDIR/dump, "
                        "for ParaView (bed.pvd) and OVITO (particles.dump); off by default")
    parser.add_argument("--force-dump", action="store_true", help="write particle output beyond 20,000 frames "
                        "or 2 GB (refused without it)")
    parser.add_argument("--threads", type=whole, default=None, help="native engine: cores a bed of 20,000 spheres "
                        "or more may use (default all; the numbers are the same on any count)")
    parser.set_defaults(func=command)


def engine_of(config, args):
    """The run's engine, given the options that are the engine's (``--threads``: the native engine's)."""
    from pdsim import engines

    if args.threads is not None and config.engine != "native":
        raise ConfigError("--threads", f"is for the native engine, not {config.engine}")
    return engines.get(config.engine, threads=args.threads) if args.threads else engines.get(config.engine)


def command(args: argparse.Namespace) -> int:
    from pdsim.cli import plot
    from pdsim.cli.options import config_from_args
    from pdsim.rundir.layout import RunDir
    from pdsim.run import prepare

    config = config_from_args(args)
    for text in config.warnings():
        log.warning("%s", text)
    if args.seeds == "auto":
        return _ensemble(config, args)
    if args.max_seeds is not None:
        raise ConfigError("--max-seeds", "caps --seeds auto; give --seeds auto too")
    if config.adaptive and config.confinement != "1d":
        log.warning("--target-error stops this run on its own error, which is too small in %s, where the bed "
                    "keeps its packing for longer than a run; --seeds auto reaches the target with seeds",
                    config.confinement)
    plot_path = writable_file(plot.target(args.plot), "--plot") if args.plot else None
    # everything that can refuse the runs, before any starts (and before a long compile)
    engine, runs = prepare(config, args.workdir, seeds=args.seeds, overwrite=args.overwrite,
                           engine=engine_of(config, args), dump_every=args.dump_every, force_dump=args.force_dump,
                           words=_flags())
    engine.warm_up(None if args.quiet else say, configs=[c for c, _ in runs])
    long_lived()
    results = [_one_run(c, d, engine, args) for c, d in runs]
    out = human(args.json)
    for result in results:
        print(summary(result), file=out)
    if len(results) > 1:
        print(pooled_summary(results), file=out)
    if plot_path is not None:
        from pdsim.rundir.timeseries import TimeSeries

        series = TimeSeries.load(RunDir(runs[0][1]).timeseries)
        print(f"  plot: {plot.last_periods(series, plot_path, title=summary(results[0]).splitlines()[0])}",
              file=out)
    if args.json:
        from pdsim.run import pooled

        emit_json(results[0].to_dict() if len(results) == 1 else
                  {"runs": [r.to_dict() for r in results], "pooled": pooled(results).to_dict()})
    return 0 if all(r.valid for r in results) else EXIT_INVALID


def seeds_count(text: str):
    """An argparse type: a whole number of seeds, or 'auto'."""
    return "auto" if text == "auto" else whole(text)


def _ensemble(config, args) -> int:
    """``--seeds auto``: seeds added until the target error is met (:func:`pdsim.run.run_ensemble`)."""
    from pdsim.run import ensemble_target, pooled, prepare, run_ensemble

    if args.plot or args.dump_every:
        raise ConfigError("--plot" if args.plot else "--dump-every", "is for one run; not with --seeds auto")
    target = ensemble_target(config, args.max_seeds, _flags())
    engine, runs = prepare(config, args.workdir, seeds=target.min_seeds, overwrite=args.overwrite,
                           engine=engine_of(config, args), words=_flags(), ensemble=True)
    engine.warm_up(None if args.quiet else say, configs=[config])
    long_lived()
    out = human(args.json)
    say(f"ensemble: seeds from {config.seed} until m/m_p is known to ± {target.error:g} from at least "
        f"{target.min_seeds} steady seeds, at most {target.max_seeds}, one after another")

    def one(c, d):
        result = _one_run(c, d, engine, args, label_seed=True)
        print(summary(result), file=out)
        return result

    results, decision = run_ensemble(config, runs[0][1].parent, target, one)
    print(pooled_summary(results, decision), file=out)
    if args.json:
        emit_json({"runs": [r.to_dict() for r in results], "pooled": pooled(results, decision).to_dict()})
    return 0 if decision.reason == "target error reached" else EXIT_INVALID


def _flags():
    from pdsim.run import Words

    return Words(workdir="--workdir", seeds="--seeds", overwrite="give --overwrite")


def _one_run(config, workdir: Path, engine, args, label_seed: bool = False):
    from pdsim.model import timestep
    from pdsim.progress import Progress
    from pdsim.run import run_replica

    label = (f"{config.confinement} {config.frequency_hz:g} Hz"
             + (f" seed {config.seed}" if label_seed or args.seeds != 1 else ""))
    progress = None if args.quiet else Progress(label, timestep.time_grid(config).dt_s)
    try:
        return run_replica(config, workdir, engine, progress=progress, overwrite=args.overwrite,
                           dump_every=args.dump_every, words=_flags())
    finally:
        if progress is not None:
            progress.close()


def summary(result) -> str:
    lines = [
        f"{result.confinement} {result.drive} ({result.engine}), f = {result.frequency_hz:g} Hz, "
        f"{result.particles} spheres, {result.n_periods} periods after {result.transient_periods}",
    ]
    if not result.valid:
        lines.append(f"INVALID: {result.invalid_reason}")
        return "\n".join(lines)
    lines += [
        f"  A_gamma/g            = {result.measured_accel_g:.4f}   (target {result.target_accel_g:.3g})",
        f"  m                    = {result.m_kg:.5g} ± {result.m_err_kg:.2g} kg",
        f"  m/m_p                = {result.m_over_mp:.4f} ± {result.m_over_mp_err:.4f}",
        f"  eta                  = {result.eta:.5f} ± {result.eta_err:.5f}",
        f"  eta/(m_p/M)          = {result.eta_over_mass_ratio:.4f} ± {result.eta_over_mass_ratio_err:.4f}"
        + (f"   (IBBM Eq. 12: {result.ibbm_eta_over_mass_ratio:.4f}, bound 2g/A: {2 / result.measured_accel_g:.4f})"
           if math.isfinite(result.ibbm_eta_over_mass_ratio) else ""),
        f"  mean z               = {result.mean_z_m:.6g} m   (-(M+m_p)g/K = {result.static_z_m:.6g} m)",
        f"  errors               : n_eff {result.n_eff_m:.0f} (m), {result.n_eff_eta:.0f} (eta) of {result.n_periods} "
        f"periods; steady from period {result.equilibration_period}; "
        + ("converged" if result.converged else f"NOT converged: {result.convergence_note}"),
        f"  {result.steps} steps of {result.dt_s:.4g} s in {result.wall_s:.1f} s; run directory {result.workdir}",
    ]
    if math.isfinite(result.settle_weight_carried):
        lines.insert(-2, f"  settled              : {result.settle_time_s:.3g} s, the box carrying "
                     f"{100 * result.settle_weight_carried:.1f} % of the bed's weight, kinetic/potential energy "
                     f"{result.settle_ke_over_pe:.2g}")
    if math.isfinite(result.envelope_drift_g):
        lines.insert(-2, f"  envelope of A_gamma/g: drifts {result.envelope_drift_g:+.3g} ± "
                     f"{result.envelope_drift_err_g:.2g} over the analysed periods")
    if math.isfinite(result.lid_gap_at_start_m):
        lines.insert(-2, f"  lid gap              = {result.lid_gap_at_start_m:.4g} m above the settled bed at the "
                     "drive's start")
    if result.stop_reason:
        lines.insert(-1, f"  length               : {result.stop_reason} after {result.n_periods} periods")
    return "\n".join(lines)


def pooled_summary(results, decision=None) -> str:
    from pdsim.run import pooled

    ensemble = pooled(results, decision)
    lines = [f"{ensemble.seeds} seeds ({ensemble.valid} valid, {ensemble.pooled_seeds} pooled), mean ± the larger of "
             "the seed spread's standard error (widened for few seeds) and the pooled errors:"]
    if decision is not None:
        lines = [f"ensemble: {decision.describe()}",
                 f"{decision.pooled_seeds} seeds pooled of {decision.seeds}, mean ± the larger of the seed "
                 "spread's standard error and the pooled errors:"]
    if not ensemble.quantities:
        lines.append(f"  no seed pooled: of {ensemble.seeds} seeds none is steady with an error of its own to trust, "
                     f"and fewer than 4 are steady (docs/statistics.md, 'One pooling rule'); run more seeds, or "
                     "longer ones")
        return "\n".join(lines)
    for name, label in (("m_over_mp", "m/m_p"), ("eta_over_mass_ratio", "eta/(m_p/M)")):
        p = ensemble.quantities[name]
        lines.append(f"  {label:<20} = {p.mean:.4f} ± {p.error:.4f}   (seed spread ± {p.seed_error:.4f}, "
                     f"pooled ± {p.pooled_error:.4f})")
        if p.run_errors_honest is False:
            lines.append(f"  warning: the seeds of {label} scatter {p.scatter:.1f}× their own errors (more than "
                         f"the {p.scatter_limit:.2f}× that honest errors reach 95 % of the time): here a single "
                         "run's error is too small; quote the seed mean")
    return "\n".join(lines)
