"""Cost of a LIGGGHTS time step: the coupled deck against the kinematic deck.

Both decks run the same configuration (160 Hz, the same time step),
interleaved, several times each, in two regimes: a bed resting in the box
(A_gamma/g = 0.5, the spheres ride with it, so both decks do the same contact
work and the difference is the cost of the coupling itself) and a driven bed
(A_gamma/g = 3.4, where the two drives also move the spheres differently); the cost is LIGGGHTS's own loop time
of the drive phase divided by its steps, so start-up, deck parsing and the
settling phase are not counted. The machine is shared: the figures are
medians, and the ratio is the median of the ratios of consecutive pairs.

    .venv/bin/python benchmarks/bench_liggghts.py [--repeats 5] [--periods 10] [--instructions]

writes benchmarks/results/liggghts.json and prints a table. ``--instructions``
also counts instructions per drive step under valgrind's callgrind (the
difference of a run of 2 and of 1 drive period, so set-up cancels): a count
does not depend on what else the machine is doing, so its ratio is the
noise-free check of the timed one.
"""

from __future__ import annotations

import argparse
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pdsim.engines.liggghts import deck, engine as liggghts, output
from pdsim import engines, model
from pdsim.model import timestep
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import RunDir, write_json

RESULTS = Path(__file__).parent / "results" / "liggghts.json"
CASES = tuple((c, a) for c in ("q1d", "3d") for a in (0.5, 3.4))
DRIVES = ("coupled", "kinematic")


def config_for(confinement: str, accel_g: float, drive: str, periods: int, settle_s: float = 0.1) -> RunConfig:
    # the bed settles as in a real run, so the resting bed is at rest; the step of 3.4 g for both
    return RunConfig(
        confinement=confinement, frequency_hz=160.0, accel_g=accel_g, drive=drive, periods=periods,
        transient=0, blocks=1, dt=contact_dt(confinement), settle_s=settle_s,
    )


def contact_dt(confinement: str) -> float:
    return timestep.time_grid(RunConfig(confinement=confinement, frequency_hz=160.0, accel_g=3.4)).dt_s


def us_per_step(config: RunConfig, workdir: Path) -> float:
    """Drive-phase microseconds per step of one LIGGGHTS run of ``config``."""
    run_dir = RunDir(workdir)
    engines.get("liggghts").run(model.setup(config), run_dir)
    seconds, steps = output.loop_times(run_dir)[-1]
    return 1e6 * seconds / steps


def instructions(config: RunConfig, workdir: Path) -> int:
    """Instructions LIGGGHTS executes for the whole run of ``config``, counted by callgrind."""
    run_dir = RunDir(workdir)
    run_dir.prepare(deck.render(model.setup(config)))
    proc = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", str(liggghts.binary()),
         "-in", deck.DECK_NAME, "-log", "none"],
        cwd=workdir, capture_output=True, text=True, check=True,
    )
    return int(re.search(r"Collected\s*:\s*(\d+)", proc.stderr).group(1))


def instructions_per_step(confinement: str, accel_g: float, drive: str, workdir: Path) -> float:
    # a short settling keeps valgrind's 50-fold slow-down affordable; it cancels in the difference
    one, two = (config_for(confinement, accel_g, drive, p, settle_s=0.01) for p in (1, 2))
    extra = instructions(two, workdir / "two") - instructions(one, workdir / "one")
    return extra / (two.drive_steps - one.drive_steps)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--periods", type=int, default=10, help="drive periods per run (160 Hz)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--instructions", action="store_true", help="also count instructions with callgrind")
    args = parser.parse_args(argv)
    if args.instructions and shutil.which("valgrind") is None:
        parser.error("--instructions needs valgrind: apt-get install -y valgrind")

    figures = {}
    with tempfile.TemporaryDirectory(prefix="pdsim-bench-") as tmp:
        for confinement, accel_g in CASES:
            name = f"{confinement}@{accel_g:g}g"
            samples = {drive: [] for drive in DRIVES}
            configs = {drive: config_for(confinement, accel_g, drive, args.periods) for drive in DRIVES}
            assert configs["coupled"].dt_s == configs["kinematic"].dt_s
            for rep in range(args.repeats):
                for drive in DRIVES:
                    cost = us_per_step(configs[drive], Path(tmp) / f"{name}-{drive}-{rep}")
                    samples[drive].append(cost)
                    print(f"  {name:10s} {drive:9s} repeat {rep + 1}/{args.repeats}: {cost:6.2f} us/step",
                          file=sys.stderr)
            pair_ratios = [c / k for c, k in zip(samples["coupled"], samples["kinematic"])]
            figures[name] = {
                "confinement": confinement,
                "accel_g": accel_g,
                "particles": configs["coupled"].n_particles,
                "dt_s": configs["coupled"].dt_s,
                "steps_per_run": configs["coupled"].drive_steps,
                "us_per_step": samples,
                "median_us_per_step": {d: statistics.median(v) for d, v in samples.items()},
                "coupled_over_kinematic": statistics.median(pair_ratios),
                "pair_ratios": pair_ratios,
            }
            if args.instructions:
                counts = {d: instructions_per_step(confinement, accel_g, d, Path(tmp) / f"cg-{name}-{d}")
                          for d in DRIVES}
                print(f"  {name:10s} instructions per step: {counts}", file=sys.stderr)
                figures[name]["instructions_per_step"] = counts
                figures[name]["instructions_coupled_over_kinematic"] = counts["coupled"] / counts["kinematic"]

    report = {
        "benchmark": "LIGGGHTS coupled vs kinematic deck, drive-phase loop time per step",
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "host": platform.node(),
        "machine": platform.machine(),
        "liggghts": engines.get("liggghts").version(),
        "repeats": args.repeats,
        "target_ratio": 1.1,
        "cases": figures,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(args.out, report)
    print(f"{'case':10s} {'spheres':>7s} {'coupled us':>11s} {'kinematic us':>13s} {'ratio':>6s} {'instr. ratio':>13s}")
    for name, fig in figures.items():
        med = fig["median_us_per_step"]
        instr = fig.get("instructions_coupled_over_kinematic")
        print(f"{name:10s} {fig['particles']:7d} {med['coupled']:11.2f} {med['kinematic']:13.2f} "
              f"{fig['coupled_over_kinematic']:6.2f} {instr if instr is None else round(instr, 3)!s:>13s}")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
