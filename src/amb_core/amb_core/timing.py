"""Timing of the graph's loops: waiting for a tick, a free-running loop's statistics (period,
period error (jitter), latency, and the share of samples whose command came on time), and a
node's turnaround (input of a sample complete to its answer sent). Durations are kept over a
bounded window so a long run costs constant memory; counts are over the whole run."""
from __future__ import annotations

import time
from collections import deque

import numpy as np

WINDOW = 100_000
# a free-running loop this many samples behind no longer controls the plant: the plant applies
# the safe command rather than a command that old (LoopTiming), and the controller sends it
# when no input came for as long
STALE_SAMPLES = 5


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
    """Statistics of a free-running loop. Each tick applies the newest command and makes the next
    sample: on time when that command answers the sample made by the tick before. A command
    that comes after the tick following its sample is late (the tick applied an older one), one
    that never comes is missing, so ticks = on_time + late + missing; while the loop runs,
    missing also holds the commands still under way (one or two).

    A command that answers a sample more than `max_command_age` samples before the tick's is
    stale: the loop has fallen that far behind (a stalled or backlogged estimator or controller)
    and the command no longer describes the plant, so the tick applies the safe command instead
    and counts it (safe_command_ticks). 0 = no limit."""

    def __init__(self, nominal_period: float, max_command_age: int = 0, window: int = WINDOW):
        self.nominal = nominal_period
        self.max_command_age = max_command_age
        self.periods = DurationWindow(window)
        self.latencies = DurationWindow(window)
        self.ticks = self.on_time = self.late = self.safe_command_ticks = 0
        self.last_ticked = -1      # the newest sample whose following tick has come

    @property
    def missing(self) -> int:
        return self.ticks - self.on_time - self.late

    def tick(self, period: float, latest_command_step: int, previous_sample: int) -> bool:
        """One loop iteration after sample `previous_sample`: its measured period, and the step
        of the newest command there is. True if the tick applies that command, False if the
        command is stale and the tick applies the safe command."""
        self.periods.add(period)
        self.ticks += 1
        self.last_ticked = previous_sample
        self.on_time += latest_command_step == previous_sample
        fresh = self.max_command_age == 0 or previous_sample - latest_command_step <= self.max_command_age
        self.safe_command_ticks += not fresh
        return fresh

    def answered(self, sample: int, latency: float) -> None:
        """The first command answering `sample` came, `latency` seconds after the sample was
        published: late if the tick after that sample has come already."""
        self.latencies.add(latency)
        self.late += sample <= self.last_ticked

    def summary(self) -> dict[str, float]:
        out = {"ticks": self.ticks, "on_time": self.on_time, "late": self.late, "missing": self.missing,
               "safe_command_ticks": self.safe_command_ticks,
               "on_time_share": self.on_time / self.ticks if self.ticks else float("nan")}
        out.update(self.periods.summary("period"))
        out.update(percentiles_us("period_error", [abs(p - self.nominal) for p in self.periods.values]))
        out.update(self.latencies.summary("latency"))
        return out


# free-running: how far past the wall clock's count a sample's step may be, in samples at least
FUTURE_MARGIN_SAMPLES = 2 * STALE_SAMPLES
FUTURE_MARGIN_S = 0.05          # ... and in seconds of the loop's rate


class StepWindow:
    """Which sample step a loop node takes as its next input: the acceptance rule that keeps a
    stray, forged or malformed message from moving the node's expected step (docs/topics.md).

    Lockstep (``rate_hz`` None): only the expected step is new input; the step answered last is
    a re-publication (answered again); every other step is refused.

    Free-running: the expected step and later ones are new input up to the newest step the wall
    clock allows, ``k0 + rate_hz (t - t0) + margin``, where ``(k0, t0)`` is the first input
    taken (its step and its time of arrival) and the margin is the larger of
    FUTURE_MARGIN_SAMPLES and FUTURE_MARGIN_S of samples; the first input itself must lie within
    the margin of the expected step (a run starts at sample 0, before which its nodes start). A
    real plant never exceeds that bound: its ticks follow the wall clock from the moment its
    first sample was answered, which is after every loop node received that sample. The anchor
    is set once, so no sequence of accepted messages can ratchet the bound forward.

    Parameters
    ----------
    rate_hz : float or None
        The loop's tick rate [Hz] (free-running), or None for lockstep.
    """

    NEW, REPEAT, PAST, FUTURE = "new", "repeat", "past", "future"

    def __init__(self, rate_hz: float | None):
        self.rate_hz = rate_hz
        self.margin = 0 if rate_hz is None else max(FUTURE_MARGIN_SAMPLES, int(rate_hz * FUTURE_MARGIN_S))
        self.anchor: tuple[int, float] | None = None

    def newest_allowed(self, now: float) -> int | None:
        """The newest step free-running input may have at time `now` [s, time.monotonic()];
        None before the first input (and in lockstep)."""
        if self.rate_hz is None or self.anchor is None:
            return None
        k0, t0 = self.anchor
        return k0 + int(self.rate_hz * max(0.0, now - t0)) + 1 + self.margin

    def classify(self, step: int, expected: int, now: float) -> str:
        """NEW, REPEAT (the step before `expected`), PAST or FUTURE for an input of sample
        `step` while the node expects `expected`, arriving at `now` [s, time.monotonic()]."""
        if step == expected - 1:
            return self.REPEAT
        if step < expected:
            return self.PAST
        if self.rate_hz is None:
            return self.NEW if step == expected else self.FUTURE
        newest = self.newest_allowed(now)
        if newest is None:
            newest = expected + self.margin
        return self.NEW if step <= newest else self.FUTURE

    def taken(self, step: int, now: float) -> None:
        """An input of sample `step` was taken at `now`: the first one anchors the window."""
        if self.anchor is None:
            self.anchor = (step, now)
