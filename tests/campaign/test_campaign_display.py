"""The campaign progress line: counts, failures, each running run's progress, time left."""

from __future__ import annotations

import io
import json

from pdsim.campaign.display import CampaignDisplay, run_fraction
from pdsim.campaign.execute import Outcome
from pdsim.campaign.record import RunRecord


def test_counts_failures_running_progress_and_time_left(tmp_path):
    running = RunRecord(tmp_path / ("b" * 16))
    running.path.mkdir()
    running.progress_file.write_text(json.dumps({"done": 250, "total": 1000, "elapsed_s": 3.0}))
    stream = io.StringIO()
    display = CampaignDisplay(total=4, complete=1, todo=3, labels={"a" * 16: "accel_g=2"}, stream=stream,
                              min_interval_s=0.0)
    display.finished(Outcome("a" * 16, "complete", wall_s=1.5, host="h"))
    display.finished(Outcome("c" * 16, "failed", error="RunFailed: boom\nmore"))
    display.tick([running])
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("complete    accel_g=2 [aaaaaaaaaaaaaaaa] on h in 1.5 s  (2/4 done, 0 failed)")
    assert "failed" in lines[1] and ": RunFailed: boom  (2/4 done, 1 failed)" in lines[1]
    assert "2/4 done, 1 failed, 1 running (25%)" in lines[2]
    assert "left" in lines[2] and "--:--" not in lines[2]


def test_a_run_without_progress_counts_as_not_started(tmp_path):
    assert run_fraction(RunRecord(tmp_path / "x")) == 0.0
