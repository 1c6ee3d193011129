"""What writing a run's time series costs, by container: the zip of .npy members uncompressed (what
pdsim writes) against deflate at levels 1 and 6 (what it wrote before), on the series of a real q1d run
of 4000 periods at 160 Hz (200,000 samples, the campaign benchmark's run). CPU time of the write and
the read, medians of 5, and the file size; every container reads back to the same doubles.

    .venv/bin/python benchmarks/bench_series.py

writes benchmarks/results/series.json and prints the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import header  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
CONTAINERS = {"stored": (zipfile.ZIP_STORED, None), "deflate-1": (zipfile.ZIP_DEFLATED, 1),
              "deflate-6": (zipfile.ZIP_DEFLATED, 6)}


def _write(series, path: Path, compression, level) -> None:
    with zipfile.ZipFile(path, "w", compression=compression, compresslevel=level) as archive:
        for name, column in series.columns.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asarray(column, dtype=float), allow_pickle=False)


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    from pdsim.model.config import RunConfig
    from pdsim.run import simulate
    from pdsim.rundir.layout import RunDir
    from pdsim.rundir.timeseries import TimeSeries

    config = RunConfig(engine="native", confinement="q1d", frequency_hz=160.0, accel_g=3.4, periods=4000,
                       transient=0)
    out = {**header("series"), "samples": None, "containers": {}}
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        print("a native q1d run of 4000 periods (a few seconds)", file=sys.stderr, flush=True)
        start = time.monotonic()
        simulate(config, scratch / "run")
        out["run_wall_s"] = time.monotonic() - start  # the whole run, its own (now uncompressed) save included
        series = TimeSeries.load(RunDir(scratch / "run").timeseries)
        out["samples"] = len(series)
        for name, (compression, level) in CONTAINERS.items():
            path = scratch / f"{name}.npz"
            writes, reads = [], []
            for _ in range(5):
                start = time.process_time()
                _write(series, path, compression, level)
                writes.append(time.process_time() - start)
                start = time.process_time()
                with np.load(path) as data:
                    back = {k: data[k] for k in data.files}
                reads.append(time.process_time() - start)
            assert all(np.array_equal(back[c], column, equal_nan=True) for c, column in series.columns.items())
            out["containers"][name] = {"write_cpu_s": statistics.median(writes), "read_cpu_s": statistics.median(reads),
                                       "bytes": path.stat().st_size}
        saved = scratch / "saved.npz"
        series.save(saved)
        out["pdsim_writes"] = next(n for n, (c, _) in CONTAINERS.items()
                                   if zipfile.ZipFile(saved).infolist()[1].compress_type == c)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "series.json").write_text(json.dumps(out, indent=2) + "\n")
    for name, row in out["containers"].items():
        print(f"{name:10s} write {1e3 * row['write_cpu_s']:7.1f} ms CPU   read {1e3 * row['read_cpu_s']:6.1f} ms CPU   "
              f"{row['bytes'] / 1e6:6.2f} MB")
    print(f"pdsim writes: {out['pdsim_writes']}; the run itself took {out['run_wall_s']:.1f} s; "
          f"{out['samples']} samples")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
