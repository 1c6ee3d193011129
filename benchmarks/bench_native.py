"""Cost of a time step: the native engine against the LIGGGHTS coupled deck, side by side.

Both engines run the same configuration (coupled drive, 160 Hz, A_gamma/g =
3.4, the same time step), interleaved, several times each. Costs per step:

* loop CPU (the headline): the CPU time of the time stepping itself.
  LIGGGHTS: the CPU seconds of a long run minus those of a short one over
  the difference of their drive steps (user+system time of the child), so
  start-up, deck parsing and settling cancel; its per-sample output (``fix
  print``) is inside its loop and counted. Native: the CPU time of the
  thread in the kernel during the drive (``drive_cpu_s`` of its stdout).
* run CPU: the long-minus-short CPU of whole runs for both engines, so the
  native engine's Python work per sample (above all formatting samples.txt)
  is counted too.
* wall: each engine's own loop time of the drive phase over its steps (the
  ``Loop time`` line both write), which other load on the machine inflates.

CPU times do not count the time a process waits for a core, so they are the
robust figures on a shared machine.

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

from pdsim import engines, model
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import RunDir, write_json

RESULTS = Path(__file__).parent / "results" / "native.json"
CASES = {"1d": 1.0, "q1d": 1.0, "3d": 0.5}
"""Confinement -> share of ``--periods`` it runs (250 spheres cost ~20x more per step in LIGGGHTS)."""
TARGETS = {"1d": 20.0, "q1d": 20.0, "3d": 3.0}
"""Speed-ups the issue asks for: 20x with 15 spheres, 3x with 250."""
ENGINES = engines.names()  # the reference (LIGGGHTS) first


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


def run_once(config: RunConfig, workdir: Path) -> tuple[float, float, float]:
    """(CPU seconds of the whole run, drive wall seconds, native kernel CPU seconds or nan) for ``config``."""
    run_dir = RunDir(workdir)
    start = _cpu_s(config.engine)
    out = engines.get(config.engine).run(model.setup(config), run_dir, None)
    cpu = _cpu_s(config.engine) - start
    seconds = out.timings["loop_s"][-1]  # the drive phase, timed by the engine itself
    return cpu, seconds, out.timings.get("drive_cpu_s", float("nan"))


def costs(confinement: str, periods: int, engine: str, workdir: Path) -> dict:
    """Microseconds per step (loop CPU, run CPU, wall) from a run of ``periods`` and one of 3x."""
    short, long = (config_for(confinement, p, engine) for p in (periods, 3 * periods))
    cpu_short, _, _ = run_once(short, workdir / "short")
    cpu_long, wall_s, kernel_s = run_once(long, workdir / "long")
    short_steps, long_steps = _grid(short).drive_steps, _grid(long).drive_steps
    run_cpu = 1e6 * (cpu_long - cpu_short) / (long_steps - short_steps)
    loop_cpu = 1e6 * kernel_s / long_steps if engine == "native" else run_cpu
    return {"loop_cpu": loop_cpu, "run_cpu": run_cpu, "wall": 1e6 * wall_s / long_steps}


def _grid(config: RunConfig):
    """The run's time grid (dt, steps), as the engines get it."""
    return model.setup(config).time


def compile_seconds(cache_dir: Path) -> float:
    """Seconds a fresh process needs to get the kernels ready with numba's cache in ``cache_dir``."""
    code = "from pdsim.engines.native.engine import compile_seconds; print(compile_seconds())"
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
        from pdsim.engines.native.engine import compile_seconds as warm_up

        warm_up()  # compile (or load) in this process before any timing
        for confinement, share in CASES.items():
            periods = max(1, round(share * args.periods))
            configs = {engine: config_for(confinement, periods, engine) for engine in ENGINES}
            assert _grid(configs["liggghts"]).dt_s == _grid(configs["native"]).dt_s
            kinds = ("loop_cpu", "run_cpu", "wall")
            found = {kind: {engine: [] for engine in ENGINES} for kind in kinds}
            for rep in range(args.repeats):
                for engine in ENGINES:
                    cost = costs(confinement, periods, engine, Path(tmp) / f"{confinement}-{engine}-{rep}")
                    for kind in kinds:
                        found[kind][engine].append(cost[kind])
                    print(f"  {confinement:4s} {engine:8s} repeat {rep + 1}/{args.repeats}: "
                          + ", ".join(f"{cost[k]:.3f} us/step {k}" for k in kinds), file=sys.stderr)
            medians = {kind: {e: statistics.median(v) for e, v in found[kind].items()} for kind in kinds}
            ratios = {kind: [lig / nat for lig, nat in zip(found[kind]["liggghts"], found[kind]["native"])]
                      for kind in kinds}
            speedup = {kind: statistics.median(r) for kind, r in ratios.items()}
            figures[confinement] = {
                "particles": configs["native"].n_particles,
                "dt_s": _grid(configs["native"]).dt_s,
                "drive_steps": [_grid(configs["native"]).drive_steps, 3 * _grid(configs["native"]).drive_steps],
                "us_per_step": found,
                "median_us_per_step": medians,
                "speedup": speedup,
                "repeat_ratios": ratios,
                "target_speedup": TARGETS[confinement],
                "meets_target": speedup["loop_cpu"] >= TARGETS[confinement],
            }

    import numba

    report = {
        "benchmark": "native engine vs LIGGGHTS coupled deck: loop CPU, run CPU and drive-phase wall time per step",
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "host": platform.node(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "liggghts": engines.get("liggghts").version(),
        "numba": numba.__version__,
        "native": engines.get("native").version(),
        "repeats": args.repeats,
        "compile_s": {"cold": compile_cold, "cached": compile_cached},
        "cases": figures,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(args.out, report)
    print(f"{'':13s} {'loop CPU us/step':>24s} {'run CPU us/step':>27s} {'wall us/step':>26s}")
    print(f"{'case':5s} {'spheres':>7s}" + f" {'liggghts':>9s} {'native':>7s} {'ratio':>6s}  " * 3 + "target")
    for name, fig in figures.items():
        med, up = fig["median_us_per_step"], fig["speedup"]
        cells = "".join(f" {med[k]['liggghts']:9.2f} {med[k]['native']:7.3f} {up[k]:5.1f}x  "
                        for k in ("loop_cpu", "run_cpu", "wall"))
        print(f"{name:5s} {fig['particles']:7d}{cells}{fig['target_speedup']:4.0f}x"
              f"{'' if fig['meets_target'] else ' (missed)'}")
    print(f"compile: {compile_cold:.1f} s cold, {compile_cached:.2f} s from numba's cache")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
