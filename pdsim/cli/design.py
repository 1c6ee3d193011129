"""``pdsim design``: from a damper's m and eta to its structure's response.

    pdsim design fit CAMPAIGN.toml [--out SURFACE.json] [--overwrite]
    pdsim design fit CAMPAIGN.toml --adaptive --target-peak-error E --base-amplitude U | --force F0
                     --from F1 --to F2 [--budget RUNS] [--initial N] [--batch N] [--workers N] [--workdir DIR]
    pdsim design predict SURFACE.json --base-amplitude U | --force F0 --from F1 --to F2 [--points N] [--overwrite]
                         [--mass M] [--stiffness K] [--damping C] [--out DIR]
    pdsim design check SURFACE.json DIRECT_CAMPAIGN.toml [--out DIR] [--overwrite]
    pdsim design optimize DESIGN.toml [--workers N]

``check`` compares a prediction with a campaign that runs the coupled system directly at fixed base
amplitudes (:mod:`pdsim.design.check`). ``fit`` turns a campaign over accelerations and frequencies (with seeds) into the surfaces
m/m_p(A_gamma, f) and eta/(m_p/M)(A_gamma, f) (:mod:`pdsim.design.surrogate`); ``predict`` gives the
primary's frequency response with the damper by harmonic balance on them (:mod:`pdsim.design.response`),
as a table (``frf.csv``) and a figure (``frf.png``). Bad input exits 2, naming the option.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pdsim.cli.common import say




def configure(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="design_command", required=True, metavar="{fit,predict,check,optimize}")
    fit = sub.add_parser("fit", help="the surfaces of m and eta of a campaign's damper", description=(
        "Fit the surfaces m/m_p(A_gamma, f) and eta/(m_p/M)(A_gamma, f) to a campaign's finished runs "
        "(pooled over their seeds), by Gaussian-process regression."))
    fit.add_argument("campaign", type=Path, help="the campaign file (accel_g and frequency_hz swept, with seeds)")
    fit.add_argument("--out", type=Path, help="the surface file (default: surface.json in the campaign's output)")
    fit.add_argument("--overwrite", action="store_true", help="replace a surface file already at --out")
    ad = fit.add_argument_group("adaptive", "sample the surfaces to a target instead of the campaign's grid: the "
                                "campaign gives the damper, its accelerations' range and its seeds (docs/design.md)")
    ad.add_argument("--adaptive", action="store_true", help="choose the runs, in rounds, for the resonance peak")
    ad.add_argument("--target-peak-error", type=float, metavar="E", help="relative error of the predicted peak to "
                    "stop at (0.01: 1 %%)")
    level = ad.add_mutually_exclusive_group()
    level.add_argument("--base-amplitude", type=float, metavar="U_M", help="the base amplitude U of the peak, m")
    level.add_argument("--force", type=float, metavar="F0_N", help="the force F0 of the peak, N")
    ad.add_argument("--from", dest="f_from", type=float, metavar="HZ", help="the band's lowest frequency")
    ad.add_argument("--to", dest="f_to", type=float, metavar="HZ", help="the band's highest frequency")
    ad.add_argument("--budget", type=int, metavar="RUNS", help="the most runs to spend, the initial design's "
                    "included (default 64)")
    ad.add_argument("--initial", type=int, metavar="POINTS", help="points of the initial design: the region's four "
                    "corners and the rest inside (default 8)")
    ad.add_argument("--batch", type=int, metavar="POINTS", help="points added a round (default 2)")
    ad.add_argument("--modes", type=Path, metavar="TABLE", help="a structure of several modes in place of the "
                    "campaign's primary (as design predict --modes)")
    ad.add_argument("--workers", type=int, help="processes for the runs (default: the cores)")
    ad.add_argument("--workdir", type=Path, help="where the runs and the rounds' journal are kept (default: "
                    "adaptive/ in the campaign's output)")
    fit.set_defaults(func=command_fit)
    pr = sub.add_parser("predict", help="the structure's frequency response with the damper", description=(
        "Predict the primary's response amplitude and phase against frequency with the damper, by harmonic "
        "balance on a fitted surface: every self-consistent amplitude at each frequency, with a band."))
    pr.add_argument("surface", type=Path, help="a surface file from pdsim design fit")
    level = pr.add_mutually_exclusive_group(required=True)
    level.add_argument("--base-amplitude", type=float, metavar="U_M", help="base excitation u = U cos wt, m")
    level.add_argument("--force", type=float, metavar="F0_N", help="a force F0 cos wt on the mass, N")
    pr.add_argument("--from", dest="f_from", type=float, required=True, metavar="HZ", help="lowest frequency")
    pr.add_argument("--to", dest="f_to", type=float, required=True, metavar="HZ", help="highest frequency")
    pr.add_argument("--points", type=int, default=60, help="frequencies, evenly spaced (default 60)")
    for name, what in (("mass", "M, kg"), ("stiffness", "K, N/m"), ("damping", "C, N s/m")):
        pr.add_argument(f"--{name}", type=float, help=f"the primary's {what} (default: the one the surface was "
                        "measured on)")
    pr.add_argument("--modes", type=Path, metavar="TABLE", help="a structure of several modes in place of the "
                    "primary: a modal table (CSV or TOML, each column's unit in its header; docs/design.md), the "
                    "damper at the point its shapes are given for, driven along the surfaces' axis")
    pr.add_argument("--out", type=Path, default=Path("frf"), help="directory for frf.csv and frf.png (default frf)")
    pr.add_argument("--overwrite", action="store_true", help="replace a prediction already in --out")
    pr.set_defaults(func=command_predict)
    ch = sub.add_parser("check", help="the predicted response against a direct simulation", description=(
        "Compare the response predicted from a surface with a campaign that drives the damper on its primary "
        "at fixed base amplitudes (amplitude_m) across frequencies, with seeds: each point's measured A_gamma/g "
        "against the prediction, and the runs' higher-harmonics share."))
    ch.add_argument("surface", type=Path, help="a surface file from pdsim design fit")
    ch.add_argument("campaign", type=Path, help="the direct campaign (amplitude_m, or primary.force_amplitude_N, and "
                    "frequency_hz swept)")
    ch.add_argument("--out", type=Path, default=Path("frf-check"), help="directory for check.csv and check.png")
    ch.add_argument("--overwrite", action="store_true", help="replace a check already in --out")
    ch.set_defaults(func=command_check)
    op = sub.add_parser("optimize", help="the best damper in a space of designs, for an objective", description=(
        "Search a space of damper fields for the best objective at an operating point, within a budget of "
        "designs each run with seeds (optuna); resumes where it stopped."))
    op.add_argument("file", type=Path, help="the design file (docs/cli.md, pdsim design)")
    op.add_argument("--workers", type=int, help="processes per design's runs (default: the cores)")
    op.set_defaults(func=command_optimize)


ADAPTIVE_OPTIONS = ("target_peak_error", "base_amplitude", "force", "f_from", "f_to", "budget", "initial", "batch",
                    "modes", "workers", "workdir")


def command_fit(args: argparse.Namespace) -> int:
    from pdsim.campaign.api import Campaign
    from pdsim.design import surrogate
    from pdsim.errors import ConfigError

    if not args.adaptive:
        given = [name for name in ADAPTIVE_OPTIONS if getattr(args, name) is not None]
        if given:
            flag = {"f_from": "--from", "f_to": "--to"}.get(given[0], "--" + given[0].replace("_", "-"))
            raise ConfigError(flag, "is an option of an adaptive fit: give --adaptive with it")
    _given(args.campaign, "campaign")
    if args.adaptive:
        return _fit_adaptive(args)
    campaign = Campaign.from_file(args.campaign)
    out = args.out or campaign.output_dir / "surface.json"
    _refuse_surface_out(out, args.overwrite)
    surface = surrogate.of_campaign(campaign)
    surface.save(out, overwrite=args.overwrite)
    say(f"surfaces of m/m_p and eta/(m_p/M) from {len(surface.accel_g)} points "
        f"(A_gamma/g {surface.accel_g.min():.3g}-{surface.accel_g.max():.3g}, "
        f"f {surface.frequency_hz.min():.4g}-{surface.frequency_hz.max():.4g} Hz) -> {out}")
    return 0


def _fit_adaptive(args: argparse.Namespace) -> int:
    from pdsim.campaign.api import Campaign
    from pdsim.cli.common import EXIT_INVALID
    from pdsim.design import adaptive
    from pdsim.errors import ConfigError
    from pdsim.rundir.layout import claim_output

    if args.target_peak_error is None:
        raise ConfigError("--target-peak-error", "is needed with --adaptive: the peak's relative error to stop at")
    if args.base_amplitude is None and args.force is None:
        raise ConfigError("--base-amplitude/--force", "one is needed with --adaptive: the level of the peak")
    for name in ("f_from", "f_to"):
        if getattr(args, name) is None:
            raise ConfigError(f"--{name[2:]}", "is needed with --adaptive: the band the peak is sought in")
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be at least 1, got {args.workers}")
    excitation, level = ("base", args.base_amplitude) if args.base_amplitude is not None else ("force", args.force)
    target = adaptive.Target(peak_error=args.target_peak_error, band_hz=(args.f_from, args.f_to), level=level,
                             excitation=excitation,
                             budget_runs=adaptive.BUDGET_RUNS if args.budget is None else args.budget,
                             initial_points=adaptive.INITIAL_POINTS if args.initial is None else args.initial,
                             batch_points=adaptive.BATCH_POINTS if args.batch is None else args.batch)
    adaptive.check_target(target, 2)
    modes = None
    if args.modes is not None:
        from pdsim.model import modal_table

        modes = modal_table.read(args.modes)
    campaign = Campaign.from_file(args.campaign)
    region = adaptive.region_of(campaign, target)  # the campaign's part of the checks, before anything is written
    _check_level(campaign, target, region, modes)
    out = args.out or campaign.output_dir / "surface_adaptive.json"
    picture = out.with_suffix(".png")
    _refuse_surface_out(out, args.overwrite)
    _refuse_surface_out(picture, args.overwrite)
    workdir = args.workdir or campaign.output_dir / "adaptive"
    with claim_output(workdir, "--workdir", (), False, (adaptive.JOURNAL,), resumes=True):
        surface, record = adaptive.run(campaign, target, workdir, workers=args.workers, say=say, modes=modes)
    surface.save(out, overwrite=args.overwrite)
    from pdsim.design import figure

    figure.draw_adaptive(surface, record, adaptive.structure_of(surface, target, modes), target, picture)
    stop = record["stop"]
    say(f"surfaces from {len(surface.accel_g)} points, {surface.made['runs']} runs, {len(record['rounds'])} rounds "
        f"({stop['reason']}) -> {out}, {picture}")
    return 0 if stop["reason"] == "target" else EXIT_INVALID


def _check_level(campaign, target, region, modes) -> None:
    """Refuse, before any run, a level that moves the structure at the band's edges outside the region's
    accelerations: the design file's check (:func:`pdsim.design.envelope.check_edges`), named by the options."""
    from pdsim.design import envelope

    sampled = envelope.Envelope(target.band_hz, target.excitation, target.level, region.accel_g, region.frequency_hz,
                                tuple(modes or ()))
    option = "--base-amplitude" if target.excitation == "base" else "--force"
    envelope.check_edges(sampled, campaign.points[0].config, option, "the campaign's sweep.accel_g")


def _given(path: Path, what: str) -> None:
    """A file named on the command line exists and is a regular file (a FIFO would be waited on)."""
    from pdsim import files
    from pdsim.errors import ConfigError, DamagedFile

    try:
        files.check_regular(path)
    except DamagedFile as err:
        raise ConfigError(what, f"{str(path)!r}: {err.reason}") from None


def _refuse_surface_out(out: Path, overwrite: bool) -> None:
    import os

    from pdsim.rundir.layout import WorkdirRefused, refuse_finished

    if out.is_dir():
        raise WorkdirRefused(f"--out {out} is a directory; give the surface file's name (e.g. {out / 'surface.json'})")
    if os.path.lexists(out) and not out.is_file() and not out.is_symlink():
        raise WorkdirRefused(f"--out {out} is not a regular file")
    refuse_finished(out.parent, (out.name,), overwrite)


MAX_POINTS = 10_000
"""Frequencies of a prediction: each is a harmonic balance of about 0.02 s (48 draws of both surfaces); more is a
mistake."""


def _finite(value, option: str, zero: bool = False) -> float:
    import math

    from pdsim.errors import ConfigError

    if value is not None and not (math.isfinite(value) and (value > 0 or (zero and value == 0))):
        raise ConfigError(option, f"must be a {'non-negative' if zero else 'positive'} finite number, got {value!r}")
    return value


def command_predict(args: argparse.Namespace) -> int:
    from pdsim.design import surrogate
    from pdsim.errors import ConfigError
    from pdsim.rundir.layout import claim_output

    values = {"mass": args.mass, "stiffness": args.stiffness, "damping": args.damping}
    for name, value in values.items():
        _finite(value, f"--{name}", zero=name == "damping")
    _finite(args.base_amplitude, "--base-amplitude")
    _finite(args.force, "--force")
    if args.modes is not None:
        given = [f"--{name}" for name, value in values.items() if value is not None]
        if given:
            raise ConfigError("--modes", f"gives the structure, and {', '.join(given)} the primary's: give one or the "
                              "other")
        from pdsim.model import modal_table

        structure_modes = modal_table.read(args.modes)
    else:
        structure_modes = None
    _finite(args.f_from, "--from")
    _finite(args.f_to, "--to")
    if not args.f_to > args.f_from:
        raise ConfigError("--from/--to", f"need 0 < from < to, got {args.f_from!r} and {args.f_to!r}")
    if not 2 <= args.points <= MAX_POINTS:
        raise ConfigError("--points", f"must be 2 to {MAX_POINTS}, got {args.points}")
    from pdsim.progress import Steps

    with Steps((lambda text: None) if args.quiet else say) as steps:
        steps(f"reading the surface {args.surface} and fitting its Gaussian processes (scikit-learn)")
        surface = surrogate.load(args.surface)
        lo, hi = float(surface.frequency_hz.min()), float(surface.frequency_hz.max())
        if args.f_from < lo or args.f_to > hi:
            raise ConfigError("--from/--to", f"{args.f_from:g}-{args.f_to:g} Hz is outside the frequencies the "
                              f"surface sampled ({lo:.4g}-{hi:.4g} Hz); it does not extrapolate")
        with claim_output(args.out, "--out", ("frf.csv", "frf.png"), args.overwrite):
            return _predict(args, surface, structure_modes, steps)


def _predict(args: argparse.Namespace, surface, structure_modes, steps) -> int:
    import numpy as np

    from pdsim.design import response
    from pdsim.errors import ConfigError

    default = response.primary_of(surface.damper["primary"])
    excitation, level = ("base", args.base_amplitude) if args.base_amplitude is not None else ("force", args.force)
    if structure_modes is not None:
        # the table's participations are Gamma under the base, the force's shapes psi under a force (as in a run)
        structure = response.structure_of(default, excitation, structure_modes)
    else:
        structure = default.replace(mass_kg=args.mass or default.mass_kg,
                                    stiffness_N_m=args.stiffness or default.stiffness_N_m,
                                    damping_N_s_m=default.damping_N_s_m if args.damping is None else args.damping)
    frequencies = np.linspace(args.f_from, args.f_to, args.points)
    progress = None
    if not args.quiet:
        from pdsim.progress import Count

        steps(f"harmonic balance at {args.points} frequencies, each with {response.DRAWS} draws of the surfaces "
              "for its band")
        count = Count("pdsim: harmonic balance", "frequencies")

        def counted(done: int, total: int) -> None:
            count(done, total)
            steps.heard()

        progress = counted
    try:
        table = response.predict(surface, structure, frequencies, level, excitation, progress=progress)
    except ConfigError as err:
        raise ConfigError("--from/--to" if err.parameter == "band" else err.parameter, err.reason) from None
    from pdsim.rundir.layout import atomic_write_text

    atomic_write_text(args.out / "frf.csv", table.to_csv(index=False))
    from pdsim.design import figure

    steps(f"drawing {args.out / 'frf.png'}")
    figure.draw(table, structure, excitation, level, args.out / "frf.png")
    found = table.dropna(subset=["accel_g"])
    say(f"{len(found)} fixed points at {table['frequency_hz'].nunique()} frequencies "
        f"({(table.groupby('frequency_hz')['branch'].max() > 0).sum()} with several branches) -> "
        f"{args.out / 'frf.csv'}, {args.out / 'frf.png'}")
    return 0


def command_check(args: argparse.Namespace) -> int:
    from pdsim.campaign.api import Campaign
    from pdsim.design import check, surrogate
    from pdsim.errors import ConfigError
    from pdsim.rundir.layout import claim_output

    surface = surrogate.load(args.surface)
    _given(args.campaign, "campaign")
    with claim_output(args.out, "--out", ("check.csv", "peaks.csv", "check.png"), args.overwrite):
        campaign = Campaign.from_file(args.campaign)
        measured = check.direct(campaign)
        column = check.LEVELS[check.excitation_of(measured)]
        if not len(measured) or column not in measured.columns or measured[column].isna().all():
            raise ConfigError("campaign", "has no finished points driven at a base amplitude (amplitude_m) or by a "
                              "force (primary.force_amplitude_N)")
        check.write(surface, measured, args.out, say, check.driven(campaign, surface))
    return 0


def command_optimize(args: argparse.Namespace) -> int:
    from pdsim.design import optimize, spec
    from pdsim.errors import ConfigError
    from pdsim.rundir.layout import claim_output

    _given(args.file, "design")
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be at least 1, got {args.workers}")
    plan = spec.read(args.file)
    with claim_output(plan.output, "output", ("designs.csv", "ranking.csv", "tradeoff.png"), False,
                      optimize.OUTPUT_FILES, resumes=True):
        return _optimize(args, plan)


def _optimize(args: argparse.Namespace, plan) -> int:
    from pdsim.cli.common import EXIT_FAILED
    from pdsim.design import confirm, figure, optimize, ranking
    from pdsim.rundir.layout import atomic_write_text

    table = optimize.run(plan, workers=args.workers, say=say)
    if not table[plan.objective].notna().any():
        if len(table):
            atomic_write_text(plan.output / "designs.csv", table.to_csv(index=False))
        say("no design finished with an objective" + (f"; see {plan.output / 'designs.csv'}" if len(table) else ""))
        return EXIT_FAILED
    atomic_write_text(plan.output / "designs.csv", table.to_csv(index=False))
    ranked = ranking.rank(table, plan.objective)
    # the study's ranking first: a confirmation killed midway leaves it, and is resumed by running again
    atomic_write_text(plan.output / "ranking.csv", ranked.to_csv(index=False))
    ranked = ranking.with_confirmed(ranked, confirm.run(plan, ranked, args.workers, say), plan.objective)
    atomic_write_text(plan.output / "ranking.csv", ranked.to_csv(index=False))
    top = ranked.iloc[0]
    figure.draw_tradeoff(table, plan.objective, top, plan.output / "tradeoff.png")
    for line in ranking.summary(ranked, plan.objective, plan.searched):
        say(line)
    params = {k: optimize.plain(top[k], spec) for k, spec in plan.searched.items()}
    left = int(table[plan.objective].isna().sum())
    say(f"best of {len(table)} designs{f' ({left} left out)' if left else ''}: {params}: {plan.objective} = "
        f"{top[plan.objective]:.4g} ± {top[plan.objective + '_err']:.2g} (m_p {top['mp_kg'] * 1e3:.4g} g); "
        f"{ranking.verdict(ranked, plan.objective)} -> {plan.output / 'ranking.csv'}, {plan.output / 'designs.csv'}, "
        f"{plan.output / 'tradeoff.png'}")
    return 0
