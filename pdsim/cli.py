"""The ``pdsim`` command line.

Exit status: 0 done; 2 bad input (nothing launched); 3 engine missing;
4 the engine failed (run directory kept); 5 the run finished but is invalid
(a sphere left the box).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

from .config import CONFINEMENTS, DRIVES, ENGINES, RunConfig
from .errors import ConfigError, EngineNotFound, PdsimError, ReadError, RunFailed

EXIT_BAD_INPUT, EXIT_NO_ENGINE, EXIT_FAILED, EXIT_INVALID = 2, 3, 4, 5


def _dt(text: str):
    if text in ("paper", "auto"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be 'paper', 'auto' or seconds, got {text!r}") from None


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Everything of a run but its state point (confinement, frequency, amplitude) and engine."""
    p.add_argument("--periods", type=int, default=RunConfig.periods,
                   help=f"periods analysed (default {RunConfig.periods})")
    p.add_argument("--transient", type=int, default=RunConfig.transient,
                   help=f"periods discarded first (default {RunConfig.transient})")
    p.add_argument("--particles", type=int, default=None, help="number of spheres (default: 15 or 250)")
    p.add_argument("--drive", choices=DRIVES, default=RunConfig.drive)
    p.add_argument("--dt", type=_dt, default=RunConfig.dt, help="'paper' (8.75e-8 s), 'auto' (default) or seconds")
    p.add_argument("--samples-per-period", type=int, default=RunConfig.samples_per_period)
    p.add_argument("--blocks", type=int, default=RunConfig.blocks, help="blocks of periods for the uncertainties")
    p.add_argument("--settle", type=float, default=RunConfig.settle_s,
                   help=f"settling time before the drive, s (default {RunConfig.settle_s:g})")
    p.add_argument("--settle-drag", type=float, default=RunConfig.settle_drag_s,
                   help=f"time constant of the drag while settling, s; 0 for none (default {RunConfig.settle_drag_s:g})")
    p.add_argument("--seed", type=int, default=RunConfig.seed, help="lattice jitter seed")
    p.add_argument("--box", type=float, nargs=2, metavar=("X_M", "Y_M"), help="lateral box size (m)")


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--confinement", required=True, help=f"one of {', '.join(CONFINEMENTS)}")
    p.add_argument("--frequency", type=float, required=True, help="drive frequency f (Hz)")
    amp = p.add_mutually_exclusive_group(required=True)
    amp.add_argument("--accel", type=float, help="target acceleration amplitude A_gamma/g")
    amp.add_argument("--amplitude", type=float, help="base amplitude U (coupled) or box amplitude (kinematic), metres")
    p.add_argument("--engine", default=RunConfig.engine, help=f"one of {', '.join(ENGINES)}")
    add_model_arguments(p)


def config_from_args(args: argparse.Namespace) -> RunConfig:
    """The RunConfig of parsed :func:`add_run_arguments` (or a parser without amplitude and engine)."""
    return RunConfig(
        confinement=args.confinement,
        frequency_hz=args.frequency,
        accel_g=args.accel,
        amplitude_m=getattr(args, "amplitude", None),
        periods=args.periods,
        transient=args.transient,
        particles=args.particles,
        drive=args.drive,
        dt=args.dt,
        engine=getattr(args, "engine", RunConfig.engine),
        samples_per_period=args.samples_per_period,
        blocks=args.blocks,
        settle_s=args.settle,
        settle_drag_s=args.settle_drag,
        seed=args.seed,
        box_m=tuple(args.box) if args.box else None,
    )


def _summary(result) -> str:
    lines = [
        f"{result.confinement} {result.drive} ({result.engine}), f = {result.frequency_hz:g} Hz, "
        f"{result.particles} spheres, {result.n_periods} periods after {result.transient_periods}",
    ]
    if not result.valid:
        lines.append(f"INVALID: {result.invalid_reason}")
        return "\n".join(lines)
    lines += [
        f"  A_gamma/g            = {result.accel_g:.4f}   (target {result.target_accel_g:.3g})",
        f"  m                    = {result.m_kg:.5g} ± {result.m_err_kg:.2g} kg",
        f"  m/m_p                = {result.m_over_mp:.4f} ± {result.m_over_mp_err:.4f}",
        f"  eta                  = {result.eta:.5f} ± {result.eta_err:.5f}",
        f"  eta/(m_p/M)          = {result.eta_over_mass_ratio:.4f} ± {result.eta_over_mass_ratio_err:.4f}"
        f"   (IBBM Eq. 12: {result.ibbm_eta_over_mass_ratio:.4f}, bound 2g/A: {2 / result.accel_g:.4f})",
        f"  mean z               = {result.mean_z_m:.6g} m   (-(M+m_p)g/K = {result.static_z_m:.6g} m)",
        f"  {result.steps} steps of {result.dt_s:.4g} s in {result.wall_s:.1f} s; run directory {result.workdir}",
    ]
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    from . import plot
    from .progress import Progress
    from .run import engine_function, simulate

    config = config_from_args(args)
    for text in config.warnings():
        print(f"warning: {text}", file=sys.stderr)
    if args.engine == "liggghts":
        from .liggghts import binary

        binary()  # fail before creating anything if LIGGGHTS is missing
    engine_function(config.engine)
    workdir = Path(args.workdir) if args.workdir else Path("runs") / time.strftime(
        f"{config.confinement}-{config.frequency_hz:g}hz-%Y%m%d-%H%M%S"
    )
    progress = Progress(f"{config.confinement} {config.frequency_hz:g} Hz", config.dt_s)
    result = simulate(config, workdir, progress)
    progress.close()
    print(_summary(result))
    if args.plot:
        from .timeseries import TimeSeries
        from .rundir import RunDir

        series = TimeSeries.load(RunDir(workdir).timeseries)
        path = plot.last_periods(series, Path(args.plot), title=_summary(result).splitlines()[0])
        print(f"  plot: {path}")
    if args.json:
        print(json.dumps(result.to_dict(), sort_keys=True))
    return 0 if result.valid else EXIT_INVALID


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pdsim", description="Particle-damper DEM simulations")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="one run: apparent mass m and loss factor eta")
    add_run_arguments(run)
    run.add_argument("--workdir", help="run directory (default runs/<confinement>-<f>hz-<time>)")
    run.add_argument("--json", action="store_true", help="print the result as one JSON line last")
    run.add_argument("--plot", help="write a PNG of the last periods of z, gamma, F, F_p")
    run.set_defaults(func=cmd_run)
    from .campaign.cli import register as register_campaign

    register_campaign(sub)
    from .crossval import register as register_crossval

    register_crossval(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.simplefilter("default")
    try:
        return args.func(args)
    except ConfigError as err:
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
    except KeyboardInterrupt:
        print("pdsim: interrupted; the run directory is kept, without a result", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
