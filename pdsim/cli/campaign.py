"""``pdsim campaign run|status|collect FILE``.

Exit status of ``run``: 0 every run complete; 1 some run failed, is damaged
or is still being run elsewhere; 2 the campaign file is refused (nothing
started); 3 an engine is missing; 7 a file could not be written (named);
130 interrupted (Ctrl-C), 143 terminated (SIGTERM). ``status`` exits 0 when
every run is complete, 1 otherwise. ``verify`` exits 0 when every rerun run
gives the recorded numbers exactly, 1 when some differ or none is finished.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter

from pdsim.campaign.states import COMPLETE, DAMAGED, EXECUTORS, FAILED, PENDING, RUNNING, STATUSES  # noqa: F401
from pdsim.errors import ConfigError
from pdsim.cli.common import EXIT_INTERRUPTED
from pdsim.signals import Terminated, sigterm_raises

EXIT_INCOMPLETE, EXIT_TERMINATED = 1, 143
SLURM_FLAGS = ("partition", "account", "time", "mem", "cpus_per_task", "max_running")
"""The command line's Slurm options, by their field in :class:`~pdsim.campaign.slurm_options.SlurmOptions`."""
"""Bad input (2) and a missing engine (3) are mapped by :func:`pdsim.cli.main`, as for ``pdsim run``."""


def configure(campaign: argparse.ArgumentParser) -> None:
    """``campaign``'s subcommands."""
    sub = campaign.add_subparsers(dest="campaign_command", required=True)

    p = sub.add_parser("run", help="run every run of the campaign that is not complete")
    p.add_argument("file", help="campaign file (campaigns/*.toml)")
    p.add_argument("--workers", type=int, help="concurrent runs (local executor; default: the number of cores)")
    p.add_argument("--executor", choices=EXECUTORS, default="local")
    p.add_argument("--scheduler", help="dask scheduler address, e.g. tcp://10.0.0.1:8786 (dask executor)")
    p.add_argument("--connect-timeout", type=float, default=30.0, metavar="SECONDS",
                   help="how long to wait for the dask scheduler (default 30)")
    p.add_argument("--retry-failed", action="store_true", help="run failed runs again too")
    slurm = p.add_argument_group("Slurm executor (over the campaign's [slurm] table; docs/campaigns.md)")
    slurm.add_argument("--partition", help="sbatch --partition")
    slurm.add_argument("--account", help="sbatch --account")
    slurm.add_argument("--time", metavar="LIMIT", help="a run's time limit (one array task a run), e.g. 0:30:00")
    slurm.add_argument("--mem", help="memory a run, e.g. 2G")
    slurm.add_argument("--cpus-per-task", type=int, metavar="N", help="cores a run (default 1)")
    slurm.add_argument("--max-running", type=int, metavar="N", help="at most N runs at once (the array's %%N)")
    slurm.add_argument("--detach", action="store_true",
                       help="submit and return; `campaign status` shows the jobs, `campaign run` again waits")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("status", help="count complete, failed and pending runs (runs nothing)")
    p.add_argument("file")
    p.add_argument("--list", action="store_true", help="one line per run")
    p.set_defaults(func=cmd_status)

    p = sub.add_parser("collect", help="one table of every run: CSV and Parquet")
    p.add_argument("file")
    p.add_argument("--out", help="path without extension (default: <output>/<campaign name>)")
    p.set_defaults(func=cmd_collect)

    p = sub.add_parser("reanalyse", help="recompute every finished run's result.json from its time series "
                       "with this pdsim's analysis (runs nothing)")
    p.add_argument("file")
    p.set_defaults(func=cmd_reanalyse)

    p = sub.add_parser("verify", help="rerun finished runs in a scratch directory and compare the numbers")
    p.add_argument("file")
    p.add_argument("--sample", type=int, metavar="N", help="rerun N finished runs chosen at random (default: all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random choice (default 0)")
    p.set_defaults(func=cmd_verify)


def _load(path: str, run_programs: bool = False):
    """The campaign and its planned runs. Only a command that runs the campaign's engines
    (``run_programs``) executes a program the file names, after saying which."""
    from pdsim.campaign import spec
    from pdsim.campaign.runner import plan, say_programs

    campaign, points = spec.load(path)
    if run_programs:
        say_programs(campaign, points)
    if campaign.ensemble is not None:
        from pdsim.campaign import ensembles

        return campaign, ensembles.grown(campaign, run_programs=run_programs)
    return campaign, plan(campaign, points, run_programs=run_programs)


def cmd_run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be at least 1, got {args.workers}")
    if args.executor == "dask" and not args.scheduler:
        raise ConfigError("--scheduler", "the dask executor needs the scheduler's address")
    if args.executor != "dask" and args.scheduler:
        raise ConfigError("--scheduler", "is only for --executor dask (the local executor would ignore it)")
    if not (args.connect_timeout > 0 and math.isfinite(args.connect_timeout)):
        raise ConfigError("--connect-timeout", f"must be a positive number of seconds, got {args.connect_timeout}")
    from pdsim.campaign import slurm_options

    given = {name: getattr(args, name) for name in SLURM_FLAGS}
    if args.executor != "slurm":
        named = [name for name, value in given.items() if value is not None] + (["detach"] if args.detach else [])
        if named:
            raise ConfigError(slurm_options.on_command_line(named[0]), "is only for --executor slurm")
    else:
        if args.workers is not None:
            raise ConfigError("--workers", "is for the local executor; on Slurm, --max-running N caps the runs at once")
        slurm_options.merged(None, given)  # checked before the campaign is read
    from pdsim.campaign.runner import describe, run, survey

    campaign, planned = _load(args.file, run_programs=True)
    options = slurm_options.merged(campaign.slurm, given) if args.executor == "slurm" else None
    if args.detach and campaign.ensemble is not None:
        raise ConfigError("--detach", "seeds = \"auto\" decides after each round of seeds whether to add more: "
                          "the command must wait for them")
    print(f"campaign {campaign.path.name}: {len(planned)} runs in {campaign.output_dir}", file=sys.stderr)
    status = 0
    summary = None
    found = None

    def run_planned(now):
        return run(campaign, now, executor=args.executor, workers=args.workers, scheduler=args.scheduler,
                   connect_timeout_s=args.connect_timeout, retry_failed=args.retry_failed, slurm=options,
                   detach=args.detach)

    try:
        with sigterm_raises():
            if campaign.ensemble is None:
                summary = run_planned(planned)
            else:
                from pdsim.campaign import ensembles

                target = campaign.ensemble
                print(f"ensembles: every state point until m/m_p is known to ± {target.error:g} from at least "
                      f"{target.min_seeds} steady seeds, at most {target.max_seeds}", file=sys.stderr)
                summary, planned, found = ensembles.run(
                    campaign, run_planned, say=lambda text: print(text, file=sys.stderr, flush=True))
    except KeyboardInterrupt:
        status = EXIT_INTERRUPTED
    except Terminated:
        status = EXIT_TERMINATED
    if summary is None:
        # Interrupted: the runs that finished are recorded; say where things stand from the files. An
        # ensemble campaign may have grown past the plan it started with: its plan is what the files ask.
        if campaign.ensemble is not None:
            from pdsim.campaign import ensembles

            planned = ensembles.grown(campaign)
        print(_status_text(planned, survey(planned)), file=sys.stderr)
        print("interrupted: completed runs are kept; run the same command again to finish the rest",
              file=sys.stderr)
        if args.executor == "slurm":
            print("the Slurm jobs go on: `pdsim campaign status` shows them; `campaign run` again waits for them "
                  "and submits only what no job holds (cancel them with scancel)", file=sys.stderr)
        return status
    if args.detach:
        from pdsim.campaign.slurm import states_text

        print(_status_text(planned, survey(planned)))
        print(states_text(campaign.output_dir, {p.key: p.label for p in planned}))
        print("submitted: the Slurm jobs run on their own; `pdsim campaign status` shows them, `pdsim campaign "
              "run` again waits for them (or `collect` reads what they recorded)")
        return 0
    print(describe(summary, planned))
    if found is not None:
        from pdsim.campaign import ensembles

        print("\n".join(ensembles.summary_lines(found)))
    invalid = _invalid_text(planned, survey(planned))
    if invalid:
        print(invalid)
    return 0 if summary.all_complete else EXIT_INCOMPLETE


def _invalid_text(planned, inspections) -> str:
    """Complete runs whose physics cannot be analysed (a sphere left the box): rerunning gives the same."""
    lines = [f"  invalid   {p.label} [{p.key}]: {inspections[p.key].result.invalid_reason}" for p in planned
             if inspections[p.key].result is not None and not inspections[p.key].result.valid]
    return "\n".join([f"{len(lines)} complete runs are invalid (no m, eta):", *lines] if lines else [])


def _unconverged_text(planned, inspections) -> str:
    """Complete, valid runs whose errors cannot be trusted (too few independent periods, or a steady
    state that starts after the discarded transient): run them longer."""
    lines = [f"  unconverged {p.label} [{p.key}]: {inspections[p.key].result.convergence_note}" for p in planned
             if inspections[p.key].result is not None and inspections[p.key].result.valid
             and not inspections[p.key].result.converged]
    return "\n".join([f"{len(lines)} complete runs are not converged (their errors are not to be trusted):",
                      *lines] if lines else [])


def _status_text(planned, inspections, listing: bool = False) -> str:
    counts = Counter(i.status for i in inspections.values())
    lines = [f"{len(planned)} runs: " + ", ".join(
        f"{counts[s]} {s}" for s in STATUSES)]
    unchecked = sorted({p.point.config.engine for p in planned if not p.version_checked})
    if unchecked:
        lines.append(f"  the {', '.join(unchecked)} engine was not asked its version (inspecting a campaign runs "
                     "no program it names): the version its runs recorded stands in for it; `pdsim campaign run` "
                     "checks it")
    for p in planned:
        inspection = inspections[p.key]
        if listing or inspection.status in (FAILED, DAMAGED):
            result = inspection.result
            note = "" if result is None or not result.valid else " converged" if result.converged else " unconverged"
            lines.append(f"  {inspection.status:<9}{note} {p.label} [{p.key}]"
                         + (f": {inspection.reason}" if inspection.reason else ""))
    return "\n".join(lines)


def cmd_status(args: argparse.Namespace) -> int:
    from pdsim.campaign.runner import survey

    campaign, planned = _load(args.file)
    print(f"campaign {campaign.path.name} ({campaign.output_dir})")
    inspections = survey(planned)
    print(_status_text(planned, inspections, args.list))
    unconverged = _unconverged_text(planned, inspections)
    if unconverged:
        print(unconverged)
    stray = _stray_text(campaign, planned)
    if stray:
        print(stray)
    from pdsim.campaign.slurm import states_text

    queue = states_text(campaign.output_dir, {p.key: p.label for p in planned})
    if queue:
        print(queue)
    invalid = _invalid_text(planned, inspections)
    if invalid:
        print(invalid)
    complete = sum(1 for i in inspections.values() if i.status == COMPLETE)
    return 0 if complete == len(planned) else EXIT_INCOMPLETE


def cmd_collect(args: argparse.Namespace) -> int:
    from pathlib import Path

    from pdsim.campaign.runner import survey
    from pdsim.campaign.table import check_replaceable, keep_older_table, table, write

    campaign, planned = _load(args.file)
    frame = table(planned, survey(planned), campaign.ensemble)
    stem = Path(args.out) if args.out else campaign.output_dir / campaign.path.stem
    check_replaceable(stem)
    kept = keep_older_table(stem, set(frame["key"][frame["status"] == COMPLETE]))
    if kept:
        print(f"the table there held complete runs this campaign file no longer has; kept it as {kept}")
    csv_path, parquet_path = write(frame, stem)
    runs = frame[frame["row"] == "run"]
    counts = Counter(runs["status"])
    pooled = len(frame) - len(runs)
    print(f"{len(runs)} runs ({counts[COMPLETE]} complete)" + (f" and {pooled} pooled rows" if pooled else "")
          + f" -> {csv_path}, {parquet_path}")
    stray = _stray_text(campaign, planned)
    if stray:
        print(stray)
    return 0


def _stray_text(campaign, planned) -> str:
    """Finished run directories of this output that no point of the file reaches (an edited base, a new
    engine version): say so, rather than leave them unmentioned."""
    runs = campaign.runs_dir
    keys = {p.key for p in planned}
    stray = [path.name for path in sorted(runs.iterdir()) if path.name not in keys
             and (path / "result.json").exists()] if runs.is_dir() else []
    if not stray:
        return ""
    return (f"{len(stray)} finished runs in {runs} belong to no point of this campaign file (made with another "
            f"version of it, or another engine or pdsim model); they are kept, and left out of the table: "
            + ", ".join(stray[:5]) + (", ..." if len(stray) > 5 else ""))


def cmd_reanalyse(args: argparse.Namespace) -> int:
    """The analysis is not part of a run's key (it does not change what the engine computed), so a
    newer analysis leaves finished runs complete with an older result.json: this brings them up to date."""
    from pdsim.campaign.record import locked
    from pdsim.campaign.runner import survey
    from pdsim.run import reanalyse

    campaign, planned = _load(args.file)
    inspections = survey(planned)
    from pdsim.errors import PdsimError

    done = [p for p in planned if inspections[p.key].status == COMPLETE]
    damaged = [p for p in planned if inspections[p.key].status == DAMAGED]
    for p in damaged:
        print(f"damaged   {p.label} [{p.key}]: {inspections[p.key].reason}; left alone", file=sys.stderr)
    redone = 0
    for n, p in enumerate(done, start=1):
        with locked(p.record) as mine:
            if not mine:
                print(f"[{n}/{len(done)}] {p.label} [{p.key}]: being run elsewhere, left alone", file=sys.stderr)
                continue
            try:
                reanalyse(p.record.path)
                redone += 1
            except PdsimError as err:  # damaged since it was surveyed: say so and go on with the others
                damaged.append(p)
                print(f"damaged   {p.label} [{p.key}]: {err}; left alone", file=sys.stderr)
    unfinished = sum(1 for p in planned if inspections[p.key].status not in (COMPLETE, DAMAGED))
    print(f"{redone} finished runs reanalysed with this pdsim ({len(damaged)} damaged, {unfinished} not finished)")
    return EXIT_INCOMPLETE if damaged else 0


def cmd_verify(args: argparse.Namespace) -> int:
    from pdsim.campaign import spec
    from pdsim.campaign.verify import describe, verify

    if args.sample is not None and args.sample < 1:
        raise ConfigError("--sample", f"must be at least 1, got {args.sample}")
    from pdsim.campaign.runner import say_programs

    campaign, points = spec.load(args.file)
    say_programs(campaign, points)
    verdicts = verify(campaign, points, args.sample, args.seed, scratch=campaign.output_dir)
    if not verdicts:
        print(f"campaign {campaign.path.name}: no finished runs to verify")
        return EXIT_INCOMPLETE
    print(describe(verdicts))
    return 0 if all(v.identical for v in verdicts) else EXIT_INCOMPLETE
