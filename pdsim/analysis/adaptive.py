"""The stop rule an adaptive engine asks during a run (see :mod:`pdsim.analysis.stopping` for when a
run has reached its target): it analyses the series so far and says when to ask again."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pdsim.analysis import apparent
from pdsim.analysis.stopping import CAP_REACHED, CHECK_GROWTH, MIN_CHECK_PERIODS, stop_reason
from pdsim.model.config import RunConfig


@dataclass
class StopRule:
    """What an adaptive engine asks at its checks (see :meth:`pdsim.engines.registry.Engine.run`)."""

    config: RunConfig

    @property
    def first_periods(self) -> int:
        """Drive periods at the first check: the transient and the least analysed periods."""
        return self.config.transient + self.config.periods

    def __call__(self, series) -> int | None:
        """None to stop now; else the drive periods at which to ask again."""
        config = self.config
        result = apparent.analyse(series, config)
        if stop_reason(config, result) != CAP_REACHED:
            return None
        n = result.n_periods
        cap = config.planned_periods
        if n >= cap:
            return None
        error = result.m_over_mp_err
        needed = math.ceil(n * (error / config.target_error) ** 2) if math.isfinite(error) else cap
        more = max(MIN_CHECK_PERIODS, min(math.ceil(CHECK_GROWTH * n), needed - n))
        return config.transient + min(cap, n + more)
