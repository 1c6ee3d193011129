"""The ``pdsim`` command line: ``run``, ``crossval``, ``campaign``, ``report``, ``figure``, ``animate``.

Exit status: 0 done; 2 bad input (nothing launched); 3 engine missing;
4 the engine failed (run directory kept); 5 the run finished but is invalid
(a sphere left the box); 6 crossval: the engines disagree; 7 a file or
directory could not be read or written (named in the message); 130
interrupted (Ctrl-C); 143 terminated (SIGTERM), 129 hung up (SIGHUP).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
import warnings
from pathlib import Path

from pdsim import engines
from pdsim.errors import ConfigError, EngineNotFound, PdsimError, ReadError, RunFailed
from pdsim.cli.options import add_config_arguments, config_from_args
from pdsim.rundir.layout import RunDir, WorkdirRefused
from pdsim.signals import Terminated, sigterm_raises

EXIT_BAD_INPUT, EXIT_NO_ENGINE, EXIT_FAILED, EXIT_INVALID, EXIT_IO = 2, 3, 4, 5, 7

log = logging.getLogger("pdsim")


def _summary(result) -> str:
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
        f"   (IBBM Eq. 12: {result.ibbm_eta_over_mass_ratio:.4f}, bound 2g/A: {2 / result.measured_accel_g:.4f})",
        f"  mean z               = {result.mean_z_m:.6g} m   (-(M+m_p)g/K = {result.static_z_m:.6g} m)",
        f"  errors               : n_eff {result.n_eff_m:.0f} (m), {result.n_eff_eta:.0f} (eta) of {result.n_periods} "
        f"periods; steady from period {result.equilibration_period}; "
        + ("converged" if result.converged else f"NOT converged: {result.convergence_note}"),
        f"  {result.steps} steps of {result.dt_s:.4g} s in {result.wall_s:.1f} s; run directory {result.workdir}",
    ]
    if result.stop_reason:
        lines.insert(-1, f"  length               : {result.stop_reason} after {result.n_periods} periods")
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    from pdsim.cli import plot

    config = config_from_args(args)
    for text in config.warnings():
        log.warning("%s", text)
    if args.seeds < 1:
        raise ConfigError("--seeds", f"must be at least 1, got {args.seeds}")
    if args.dump_every is not None:
        from pdsim.rundir import frames
        from pdsim import model

        frames.schedule(model.setup(config).time, args.dump_every)  # refused before anything is launched
    engine = engines.get(config.engine)
    engine.check()  # fail before creating anything if the engine is missing
    plot_path = writable_file(plot.target(args.plot), "--plot") if args.plot else None
    workdir = Path(args.workdir) if args.workdir else Path("runs") / time.strftime(
        f"{config.confinement}-{config.frequency_hz:g}hz-%Y%m%d-%H%M%S"
    )
    from pdsim.run import replicas

    runs = replicas(config, workdir, args.seeds)
    for _, directory in runs:
        RunDir(directory).claim(args.overwrite)  # refuse before launching, not after
    results = [_one_run(c, d, engine, args) for c, d in runs]
    for result in results:
        print(_summary(result))
    if len(results) > 1:
        print(_pooled_summary(results))
    if args.json:
        record = results[0].to_dict() if len(results) == 1 else {
            "runs": [r.to_dict() for r in results], "pooled": _pooled(results)}
        print(json.dumps(record, sort_keys=True), flush=True)
    if plot_path is not None:
        from pdsim.rundir.timeseries import TimeSeries

        series = TimeSeries.load(RunDir(runs[0][1]).timeseries)
        print(f"  plot: {plot.last_periods(series, plot_path, title=_summary(results[0]).splitlines()[0])}")
    return 0 if all(r.valid for r in results) else EXIT_INVALID


def _one_run(config, workdir: Path, engine, args):
    from pdsim.progress import Progress
    from pdsim.run import simulate

    label = f"{config.confinement} {config.frequency_hz:g} Hz" + (f" seed {config.seed}" if args.seeds > 1 else "")
    progress = None if args.quiet else Progress(label, config.dt_s)
    try:
        return simulate(config, workdir, progress, engine, overwrite=args.overwrite, dump_every=args.dump_every)
    finally:
        if progress is not None:
            progress.close()


def _pooled(results) -> dict:
    """The seeds combined (valid runs only): mean, error from their spread, pooled own errors."""
    from pdsim.analysis import statistics

    valid = [r for r in results if r.valid]
    out = {"seeds": len(results), "valid": len(valid)}
    for name in ("measured_accel_g", "m_over_mp", "eta_over_mass_ratio"):
        errors = [getattr(r, name + "_err", float("nan")) for r in valid]
        pooled = statistics.pool([getattr(r, name) for r in valid], errors)
        out[name] = {"mean": pooled.mean, "seed_error": pooled.seed_error, "pooled_error": pooled.pooled_error,
                     "error": pooled.error, "scatter": pooled.scatter, "scatter_limit": pooled.scatter_limit,
                     "run_errors_honest": pooled.run_errors_honest}
    return out


def _pooled_summary(results) -> str:
    pooled = _pooled(results)
    lines = [f"{pooled['seeds']} seeds ({pooled['valid']} valid), mean ± the larger of the seed spread's "
             "standard error and the pooled errors:"]
    for name, label in (("m_over_mp", "m/m_p"), ("eta_over_mass_ratio", "eta/(m_p/M)")):
        p = pooled[name]
        lines.append(f"  {label:<20} = {p['mean']:.4f} ± {p['error']:.4f}   (seed spread ± {p['seed_error']:.4f}, "
                     f"pooled ± {p['pooled_error']:.4f})")
        if p["run_errors_honest"] is False:
            lines.append(f"  warning: the seeds of {label} scatter {p['scatter']:.1f}× their own errors (more than "
                         f"the {p['scatter_limit']:.2f}× that honest errors reach 95 % of the time): here a single "
                         "run's error is too small; quote the seed mean")
    return "\n".join(lines)


def _whole(text: str) -> int:
    """An argparse type: a whole number (argparse's own message names the option)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None


def writable_file(path: Path, flag: str) -> Path:
    """``path`` if a file can be written there (its directory exists and is writable), else bad input."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(flag, f"{path} is a directory; give a file name")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(flag, f"the directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ConfigError(flag, f"the directory {parent} is not writable")
    return path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pdsim", description="Particle-damper DEM simulations: the apparent "
                                     "mass m and loss factor eta a box of spheres adds to a vibrating structure")
    noise = parser.add_mutually_exclusive_group()
    noise.add_argument("-v", "--verbose", action="store_true", help="say what is launched and where")
    noise.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only, no progress")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="one run: apparent mass m and loss factor eta")
    add_config_arguments(run)
    run.add_argument("--workdir", help="run directory (default runs/<confinement>-<f>hz-<time>)")
    run.add_argument("--overwrite", action="store_true", help="replace a finished run in --workdir")
    run.add_argument("--seeds", type=int, default=1, help="independent replicas with consecutive seeds, in "
                     "--workdir/seed<k>; prints each and their combination (default 1)")
    run.add_argument("--json", action="store_true", help="print the result as one JSON line last")
    run.add_argument("--plot", help="write a PNG of the last periods of z, gamma, F, F_p")
    run.add_argument("--dump-every", type=_whole, metavar="SAMPLES", help="write the spheres and the box every "
                     "SAMPLES samples of the drive (samples_per_period of them per period) into WORKDIR/dump, "
                     "for ParaView (bed.pvd) and OVITO (particles.dump); off by default")
    run.set_defaults(func=cmd_run)
    from pdsim.cli.campaign import register as register_campaign
    from pdsim.studies.crossval import register as register_crossval
    from pdsim.studies.animate import register as register_animate
    from pdsim.cli.paper import register as register_paper

    register_crossval(sub)
    register_campaign(sub)
    register_paper(sub)
    register_animate(sub)
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.INFO if args.verbose else logging.ERROR if args.quiet else logging.WARNING
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("pdsim: %(levelname)s: %(message)s"))
    root = logging.getLogger("pdsim")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(args)
    warnings.simplefilter("default")
    try:
        with sigterm_raises():
            return args.func(args)
    except (ConfigError, WorkdirRefused) as err:
        print(f"pdsim: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except EngineNotFound as err:
        print(f"pdsim: error: {err}", file=sys.stderr)
        return EXIT_NO_ENGINE
    except (RunFailed, ReadError) as err:
        print(f"pdsim: error: {err}", file=sys.stderr)
        return EXIT_FAILED
    except PdsimError as err:
        print(f"pdsim: error: {err}", file=sys.stderr)
        return EXIT_FAILED
    except BrokenPipeError:
        # the reader went away (``pdsim ... | head``): not an error of pdsim's; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        print(f"pdsim: error: {where}{err.strerror or err}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print("pdsim: interrupted; what finished is kept, an unfinished run directory has no result",
              file=sys.stderr)
        return 130
    except Terminated as stop:
        print(f"pdsim: terminated by signal {stop.signum}; what finished is kept, an unfinished run directory "
              "has no result", file=sys.stderr)
        return stop.exit_status


if __name__ == "__main__":
    sys.exit(main())
