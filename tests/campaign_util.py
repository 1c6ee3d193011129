"""Helpers of the campaign tests: tiny LIGGGHTS campaigns, the CLI as a process, reading run records."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from pdsim.campaign import spec
from pdsim.campaign.runner import plan, survey

TINY = """
[base]
confinement = "q1d"
frequency_hz = 160
periods = {periods}
transient = 1
blocks = 2
samples_per_period = 50
settle_s = 0.002
settle_check = false

[sweep]
accel_g = {accels}
"""
"""A 15-sphere column for a few periods: a couple of seconds per run with LIGGGHTS."""


def write_campaign(directory: Path, accels, periods: int = 4, name: str = "tiny") -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.toml"
    path.write_text(TINY.format(periods=periods, accels=json.dumps([float(a) for a in accels])))
    return path


def cli(*args: str, env: dict | None = None, timeout: float = 120, cwd: Path | None = None,
        preexec_fn=None) -> subprocess.CompletedProcess:
    """``pdsim ARGS`` in a separate process (the runner must be killable without killing pytest)."""
    return subprocess.run([sys.executable, "-m", "pdsim.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})}, cwd=cwd, preexec_fn=preexec_fn)


NATIVE_CAMPAIGN = """description = "short native runs"
output = "{output}"

[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
periods = {periods}
transient = {transient}
samples_per_period = {samples}
settle_s = {settle_s}
settle_check = false

[sweep]
accel_g = {accels}
"""
"""A few periods of the 15-sphere column with the native engine: a fraction of a second per run."""


def native_campaign(accels=(3,), output: str = "out", periods: int = 2, transient: int = 0, samples: int = 20,
                    settle_s: float = 0.002) -> str:
    return NATIVE_CAMPAIGN.format(output=output, periods=periods, transient=transient, samples=samples,
                                  settle_s=settle_s, accels=json.dumps([float(a) for a in accels]))


def statuses(path: Path) -> dict[str, str]:
    campaign, points = spec.load(path)
    return {key: inspection.status for key, inspection in survey(plan(campaign, points)).items()}


def output_dir(path: Path) -> Path:
    return spec.read(path).output_dir


def provenances(path: Path) -> dict[str, dict]:
    runs = output_dir(path) / "runs"
    return {p.parent.name: json.loads(p.read_text()) for p in runs.glob("*/provenance.json")}


def events(path: Path) -> list[dict]:
    log = output_dir(path) / "events.jsonl"
    return [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
