"""Coil amplifiers of paper 000 §2.1.1: voltage limit of the DC link and the proportional current loop."""
from __future__ import annotations

from enum import Enum

from .compiled import jitable


class AmplifierMode(str, Enum):
    CURRENT = "current"              # proportional current loop u = K_c (i_r - i), eq. (11) voltage limit
    IDEAL_CURRENT = "ideal_current"  # the coil current equals its reference at every instant
    VOLTAGE = "voltage"              # the command is the coil voltage, eq. (11) voltage limit


# eq. (11): beyond u_dc the output keeps 1% of the excess slope, so the map stays invertible
# and its derivative (used by Jacobians) never vanishes.
SATURATED_SLOPE = 0.01


@jitable
def limited_voltage(u_ref: float, u_dc: float) -> float:
    """eq. (11): u = u_r inside +-u_dc, else sign(u_r) 0.99 u_dc + 0.01 u_r."""
    if -u_dc < u_ref < u_dc:
        return u_ref
    knee = (1.0 - SATURATED_SLOPE) * u_dc    # continuous at |u_r| = u_dc
    return (knee if u_ref > 0.0 else -knee) + SATURATED_SLOPE * u_ref


@jitable
def limited_voltage_slope(u_ref: float, u_dc: float) -> float:
    """d u / d u_r of eq. (11) (left-closed rule at |u_r| = u_dc: the saturated slope)."""
    return 1.0 if -u_dc < u_ref < u_dc else SATURATED_SLOPE


@jitable
def limited_current_reference(i_ref: float, lowest: float, highest: float) -> float:
    """Reference limiter of a current amplifier: references outside [lowest, highest] are clipped."""
    return lowest if i_ref < lowest else highest if i_ref > highest else i_ref


@jitable
def current_reference_slope(i_ref: float, lowest: float, highest: float) -> float:
    return 1.0 if lowest <= i_ref <= highest else 0.0
