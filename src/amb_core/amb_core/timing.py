"""Timing of a free-running loop: waiting for a tick, and the loop's statistics (period, period
error (jitter), latency, and the share of samples whose command came on time, kept over a
bounded window so a long run costs constant memory; counts are over the whole run)."""
from __future__ import annotations

import time
from collections import deque

import numpy as np

WINDOW = 100_000


def percentiles_us(values) -> dict[str, float]:
    """p50, p99 and max of a series of durations in seconds, in microseconds."""
    if not values:
        return {"p50_us": float("nan"), "p99_us": float("nan"), "max_us": float("nan")}
    a = np.asarray(values, dtype=float) * 1e6
    return {"p50_us": float(np.percentile(a, 50)), "p99_us": float(np.percentile(a, 99)), "max_us": float(a.max())}


def wait_until(deadline: float, poll: float = 0.0) -> None:
    """Return at time.monotonic() >= deadline: sleep until `poll` seconds before it, then poll
    the clock (each poll releases the GIL). A sleep alone can end late by the wake-up latency
    of the machine, which on virtual CPUs reached 0.4-0.8 ms even under SCHED_FIFO
    (bench/tick_wake.py); polling the last part costs that part of a core."""
    delay = deadline - poll - time.monotonic()
    if delay > 0:
        time.sleep(delay)
    while time.monotonic() < deadline:
        time.sleep(0)


class LoopTiming:
    def __init__(self, nominal_period: float, window: int = WINDOW):
        self.nominal = nominal_period
        self.periods: deque[float] = deque(maxlen=window)
        self.latencies: deque[float] = deque(maxlen=window)
        self.ticks = self.on_time = self.late = self.missing = 0

    @staticmethod
    def outcome(latest_command_step: int | None, previous_sample: int) -> str:
        """A command answering the previous sample is on time, an older one late, none missing."""
        if latest_command_step is None:
            return "missing"
        return "on_time" if latest_command_step == previous_sample else "late"

    def tick(self, period: float, outcome: str) -> None:
        """One loop iteration: its measured period and whether the command it applied answered
        the previous sample ('on_time'), an older one ('late') or none at all ('missing')."""
        self.periods.append(period)
        self.ticks += 1
        setattr(self, outcome, getattr(self, outcome) + 1)

    def latency(self, seconds: float) -> None:
        """Sensor publication of a sample to the arrival of the command that answers it."""
        self.latencies.append(seconds)

    def summary(self) -> dict[str, float]:
        errors = [abs(p - self.nominal) for p in self.periods]
        out = {"ticks": self.ticks, "on_time": self.on_time, "late": self.late, "missing": self.missing,
               "on_time_share": self.on_time / self.ticks if self.ticks else float("nan")}
        out.update({f"period_{k}": v for k, v in percentiles_us(self.periods).items()})
        out.update({f"period_error_{k}": v for k, v in percentiles_us(errors).items()})
        out.update({f"latency_{k}": v for k, v in percentiles_us(self.latencies).items()})
        return out
