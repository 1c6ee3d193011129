"""Cost of a time step: the native engine against the LIGGGHTS coupled deck, side by side.

Both engines run the same configuration (coupled drive, 160 Hz, A_gamma/g =
3.4, the same time step), interleaved, several times each. Two costs per step:

* CPU: the CPU seconds of a long run minus those of a short one, over the
  difference of their drive steps (LIGGGHTS: the child process's user+system
  time; native: this process's), so start-up, deck parsing, settling and
  compilation cancel. On a shared machine this is the robust figure: it does
  not count the time a process waits for a core. The speed-up is from it.
* wall: each engine's own loop time of the drive phase over its steps (the
  ``Loop time`` line both write), which other load on the machine inflates.

Compilation is timed apart, in fresh processes: once with an empty numba
cache (a true compile) and once loading the cache that run left. Figures are
medians over the repeats; the speed-up is the median of the ratios of the
repeats' CPU costs.

    .venv/bin/python benchmarks/bench_native.py [--repeats 5] [--periods 20]

writes benchmarks/results/native.json and prints a table.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pdsim import deck, liggghts
from pdsim.config import RunConfig
from pdsim.run import engine_function
from pdsim.rundir import RunDir, write_json

RESULTS = Path(__file__).parent / "results" / "native.json"
CASES = {"1d": 1.0, "q1d": 1.0, "3d": 0.5}
"""Confinement -> share of ``--periods`` it runs (250 spheres cost ~20x more per step in LIGGGHTS)."""
TARGETS = {"1d": 20.0, "q1d": 20.0, "3d": 3.0}
"""Speed-ups the issue asks for: 20x with 15 spheres, 3x with 250."""
ENGINES = ("liggghts", "native")


def config_for(confinement: str, periods: int, engine: str) -> RunConfig:
    return RunConfig(
        confinement=confinement, frequency_hz=160.0, accel_g=3.4, drive="coupled", periods=periods,
        transient=0, blocks=1, settle_s=0.002, engine=engine,
    )


def _cpu_s(engine: str) -> float:
    """CPU seconds so far of what runs ``engine``: finished child processes, or this process."""
    if engine == "liggghts":
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime
    return time.process_time()


def run_once(config: RunConfig, workdir: Path) -> tuple[float, float]:
    """(CPU seconds of the whole run, drive-phase wall microseconds per step) for ``config``."""
    run_dir = RunDir(workdir)
    start = _cpu_s(config.engine)
    engine_function(config.engine)(config, run_dir, None)
    cpu = _cpu_s(config.engine) - start
    seconds, steps = liggghts.loop_times(run_dir)[-1]
    assert steps == config.drive_steps
    return cpu, 1e6 * seconds / steps


def costs(confinement: str, periods: int, engine: str, workdir: Path) -> tuple[float, float]:
    """(marginal CPU us/step, wall us/step of the long run) from a run of ``periods`` and one of 3x."""
    short, long = (config_for(confinement, p, engine) for p in (periods, 3 * periods))
    cpu_short, _ = run_once(short, workdir / "short")
    cpu_long, wall = run_once(long, workdir / "long")
    return 1e6 * (cpu_long - cpu_short) / (long.drive_steps - short.drive_steps), wall


def compile_seconds(cache_dir: Path) -> float:
    """Seconds a fresh process needs to get the kernels ready with numba's cache in ``cache_dir``."""
    code = "from pdsim.native import compile_seconds; print(compile_seconds())"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--periods", type=int, default=20, help="drive periods per 15-sphere run (160 Hz)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)

    figures = {}
    with tempfile.TemporaryDirectory(prefix="pdsim-bench-") as tmp:
        cache = Path(tmp) / "numba-cache"
        compile_cold = compile_seconds(cache)
        compile_cached = compile_seconds(cache)
        print(f"  compile: {compile_cold:.1f} s cold, {compile_cached:.2f} s from the cache", file=sys.stderr)
        engine_function("native")  # compile (or load) in this process before any timing
        from pdsim.native import compile_seconds as warm_up

        warm_up()
        for confinement, share in CASES.items():
            periods = max(1, round(share * args.periods))
            configs = {engine: config_for(confinement, periods, engine) for engine in ENGINES}
            assert configs["liggghts"].dt_s == configs["native"].dt_s
            cpu = {engine: [] for engine in ENGINES}
            wall = {engine: [] for engine in ENGINES}
            for rep in range(args.repeats):
                for engine in ENGINES:
                    c, w = costs(confinement, periods, engine, Path(tmp) / f"{confinement}-{engine}-{rep}")
                    cpu[engine].append(c)
                    wall[engine].append(w)
                    print(f"  {confinement:4s} {engine:8s} repeat {rep + 1}/{args.repeats}: {c:8.3f} us/step CPU, "
                          f"{w:8.3f} us/step wall", file=sys.stderr)
            ratios = [lig / nat for lig, nat in zip(cpu["liggghts"], cpu["native"])]
            speedup = statistics.median(ratios)
            figures[confinement] = {
                "particles": configs["native"].n_particles,
                "dt_s": configs["native"].dt_s,
                "steps_per_run": [configs["native"].drive_steps, 3 * configs["native"].drive_steps],
                "cpu_us_per_step": cpu,
                "wall_us_per_step": wall,
                "median_cpu_us_per_step": {e: statistics.median(v) for e, v in cpu.items()},
                "median_wall_us_per_step": {e: statistics.median(v) for e, v in wall.items()},
                "speedup": speedup,
                "speedup_wall": statistics.median(wall["liggghts"]) / statistics.median(wall["native"]),
                "repeat_ratios": ratios,
                "target_speedup": TARGETS[confinement],
                "meets_target": speedup >= TARGETS[confinement],
            }

    import numba

    report = {
        "benchmark": "native engine vs LIGGGHTS coupled deck: marginal CPU time and drive-phase wall time per step",
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "host": platform.node(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "liggghts": liggghts.version(),
        "numba": numba.__version__,
        "template_digest": deck.template_digest(),
        "repeats": args.repeats,
        "compile_s": {"cold": compile_cold, "cached": compile_cached},
        "cases": figures,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(args.out, report)
    print(f"{'':13s} {'CPU us/step':>23s} {'':10s} {'wall us/step':>20s}")
    print(f"{'case':5s} {'spheres':>7s} {'liggghts':>11s} {'native':>9s} {'speed-up':>9s}  {'liggghts':>9s} "
          f"{'native':>8s} {'ratio':>6s}  target")
    for name, fig in figures.items():
        cpu, wall = fig["median_cpu_us_per_step"], fig["median_wall_us_per_step"]
        print(f"{name:5s} {fig['particles']:7d} {cpu['liggghts']:11.2f} {cpu['native']:9.3f} {fig['speedup']:8.1f}x  "
              f"{wall['liggghts']:9.2f} {wall['native']:8.3f} {fig['speedup_wall']:5.1f}x  "
              f"{fig['target_speedup']:4.0f}x{'' if fig['meets_target'] else ' (missed)'}")
    print(f"compile: {compile_cold:.1f} s cold, {compile_cached:.2f} s from numba's cache")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
