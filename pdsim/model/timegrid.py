"""The time grid of a run: settling steps, then whole periods of whole samples of whole steps."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TimeGrid:
    """Steps of the settling phase and of the drive; samples every ``steps_per_sample`` steps."""

    dt_s: float
    settle_steps: int
    steps_per_sample: int
    samples_per_period: int
    drive_periods: int

    @property
    def steps_per_period(self) -> int:
        return self.steps_per_sample * self.samples_per_period

    @property
    def drive_steps(self) -> int:
        return self.drive_periods * self.steps_per_period

    @property
    def total_steps(self) -> int:
        return self.settle_steps + self.drive_steps

    @property
    def drive_samples(self) -> int:
        return self.drive_steps // self.steps_per_sample

    @property
    def sample_interval_s(self) -> float:
        return self.dt_s * self.steps_per_sample
