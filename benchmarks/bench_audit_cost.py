"""What the energy audit and the settling measure cost a LIGGGHTS run: the same 3d deck with
and without them (the run deck against the digest deck, which compute the same trajectory), side by side,
alternating, the drive's loop time per step from LIGGGHTS's own timer. Writes results/audit_cost.json.

    .venv/bin/python benchmarks/bench_audit_cost.py     # about 2 minutes
"""

from __future__ import annotations

import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

OUT = Path(__file__).parent / "results" / "audit_cost.json"
REPEATS = 3


def main() -> int:
    import argparse

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    from pdsim import RunConfig
    from pdsim.engines.liggghts import deck
    from pdsim.engines.liggghts.engine import binary
    from pdsim.model import build

    config = RunConfig(confinement="3d", frequency_hz=160.0, accel_g=4.0, periods=40, transient=20, settle_s=0.1)
    setup = build.setup(config)
    per_step = {"with": [], "without": []}
    for _ in range(REPEATS):
        for name, measure in (("without", False), ("with", True)):
            with tempfile.TemporaryDirectory() as tmp:
                for file, text in deck.render(setup, measure=measure).items():
                    (Path(tmp) / file).write_text(text)
                subprocess.run([str(binary()), "-in", deck.DECK_NAME, "-log", "log.txt"], cwd=tmp, check=True,
                               capture_output=True)
                loops = [line.split() for line in (Path(tmp) / "log.txt").read_text().splitlines()
                         if line.startswith("Loop time of")]
                # the drive's runs: every loop after settling's (one or two of them)
                drive = [(float(w[3]), int(w[8])) for w in loops]
                settle = 2 if measure else 1
                seconds = sum(s for s, _ in drive[settle:])
                steps = sum(n for _, n in drive[settle:])
                per_step[name].append(seconds / steps * 1e6)
                print(f"{name} the audit: {per_step[name][-1]:.2f} us per drive step", flush=True)
    medians = {k: statistics.median(v) for k, v in per_step.items()}
    out = {"date": time.strftime("%Y-%m-%d"), "bed": "3d, 250 spheres, 160 Hz, 4 g", "repeats": REPEATS,
           "us_per_step": per_step, "median_us_per_step": medians,
           "ratio_with_over_without": medians["with"] / medians["without"]}
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"ratio {out['ratio_with_over_without']:.3f} -> {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
