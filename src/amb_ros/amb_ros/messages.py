"""Conversion between amb_interfaces messages and plain numbers, and the checks every received
message passes before it can influence an estimate or a command."""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time


FRAME_ID = "beam"   # header.frame_id of the beam graph's messages; other rigs name theirs


def stamp_ns(step: int, sample_time: float) -> int:
    """Plant time of sample `step` (k Ts) in integer nanoseconds."""
    return int(round(step * sample_time * 1e9))


def stamp(step: int, sample_time: float) -> Time:
    """Plant time of sample `step` as a message time, exact in integer nanoseconds."""
    ns = stamp_ns(step, sample_time)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def fill(msg, step: int, sample_time: float, frame_id: str = FRAME_ID):
    msg.header.stamp = stamp(step, sample_time)
    msg.header.frame_id = frame_id
    msg.step = step
    return msg


class Rejected(Exception):
    """A message that must not be used: why, in a few words (counted on /diagnostics)."""


def checked_values(values, length: int, what: str) -> list[float]:
    """The array of a message, if it has `length` finite entries."""
    if len(values) != length:
        raise Rejected(f"{what}: expected {length} values, got {len(values)}")
    out = [float(v) for v in values]
    if not all(math.isfinite(v) for v in out):
        raise Rejected(f"{what}: non-finite value")
    return out
