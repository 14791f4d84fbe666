"""Timing of the graph's loops: waiting for a tick, a free-running loop's statistics (period,
period error (jitter), latency, and the share of samples whose command came on time), and a
node's turnaround (input of a sample complete to its answer sent). Durations are kept over a
bounded window so a long run costs constant memory; counts are over the whole run."""
from __future__ import annotations

import time
from collections import deque

import numpy as np

WINDOW = 100_000


def percentiles_us(name: str, values) -> dict[str, float]:
    """{name}_p50_us, _p99_us and _max_us of a series of durations in seconds."""
    if not values:
        return {f"{name}_p50_us": float("nan"), f"{name}_p99_us": float("nan"), f"{name}_max_us": float("nan")}
    a = np.asarray(values, dtype=float) * 1e6
    return {f"{name}_p50_us": float(np.percentile(a, 50)), f"{name}_p99_us": float(np.percentile(a, 99)),
            f"{name}_max_us": float(a.max())}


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


class DurationWindow:
    """The last `window` durations [s] of something a loop does once per sample."""

    def __init__(self, window: int = WINDOW):
        self.values: deque[float] = deque(maxlen=window)
        self.count = 0

    def add(self, seconds: float) -> None:
        self.values.append(seconds)
        self.count += 1

    def summary(self, name: str) -> dict[str, float]:
        """{name}_p50_us, _p99_us, _max_us over the window."""
        return percentiles_us(name, list(self.values))   # a copy: a tick thread may be appending


class LoopTiming:
    def __init__(self, nominal_period: float, window: int = WINDOW):
        self.nominal = nominal_period
        self.periods = DurationWindow(window)
        self.latencies = DurationWindow(window)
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
        self.periods.add(period)
        self.ticks += 1
        setattr(self, outcome, getattr(self, outcome) + 1)

    def latency(self, seconds: float) -> None:
        """Sensor publication of a sample to the arrival of the command that answers it."""
        self.latencies.add(seconds)

    def summary(self) -> dict[str, float]:
        out = {"ticks": self.ticks, "on_time": self.on_time, "late": self.late, "missing": self.missing,
               "on_time_share": self.on_time / self.ticks if self.ticks else float("nan")}
        out.update(self.periods.summary("period"))
        out.update(percentiles_us("period_error", [abs(p - self.nominal) for p in self.periods.values]))
        out.update(self.latencies.summary("latency"))
        return out
