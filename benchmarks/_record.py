"""What every benchmark's result file says about when and where it was measured."""

from __future__ import annotations

import os
import platform
import sys
from datetime import datetime, timezone


def header(benchmark: str) -> dict:
    """Date (UTC), machine and the load just before measuring (the machines are shared)."""
    return {"benchmark": benchmark, "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": sys.version.split()[0],
                        "load_before": os.getloadavg()[0]}}
