"""The beam graph's messages of one sample, built in one place for the nodes and for the offline
recording (`amb-hil sim --out`), so both write the same topics with the same fields."""
from __future__ import annotations

import numpy as np
from rosgraph_msgs.msg import Clock

from amb_core.amplifier import AmplifierMode
from amb_core.beam.sensors import BeamReading
from amb_interfaces import msg as amb_msg

from .messages import fill, stamp
from .topics import CLOCK_TOPIC, command_topic

TRUE_STATE_NAMES = ["theta[rad]", "theta_dot[rad/s]", "flux_1[Wb]", "flux_2[Wb]", "current_1[A]", "current_2[A]"]


def sensor_messages(k: int, dt: float, truth, reading: BeamReading, clock: bool = True) -> list[tuple[str, object]]:
    """(topic, message) of sample k in publication order. What the estimator waits for (angle,
    currents) goes first, so the ring's critical path carries two messages, not six; then the
    applied voltages, flux densities, ground truth (plant state and true coil currents), clock."""
    msgs = [
        ("current", fill(amb_msg.CoilCurrent(current=list(reading.currents)), k, dt)),
        ("angle", fill(amb_msg.Angle(angle=[reading.theta]), k, dt)),
        ("voltage", fill(amb_msg.CoilVoltage(voltage=list(reading.voltages)), k, dt)),
        ("flux_density", fill(amb_msg.FluxDensity(flux_density=list(reading.flux_densities)), k, dt)),
        ("sim/true_state", fill(amb_msg.TrueState(state_names=TRUE_STATE_NAMES, state=[float(v) for v in truth]), k, dt)),
    ]
    if clock:
        msgs.append((CLOCK_TOPIC, Clock(clock=stamp(k, dt))))
    return msgs


def estimate_message(k: int, dt: float, estimator: str, state_names, est) -> amb_msg.StateEstimate:
    return fill(amb_msg.StateEstimate(
        estimator=estimator, state_names=list(state_names), state=[float(v) for v in est.state],
        covariance=[] if est.covariance is None else np.asarray(est.covariance).ravel().tolist(),
        innovation=np.asarray(est.innovation, dtype=float).tolist(), nis=float(est.nis)), k, dt)


def command_field(amplifier: AmplifierMode) -> str:
    return "voltage" if amplifier is AmplifierMode.VOLTAGE else "current"


def command_message(amplifier: AmplifierMode, k: int, dt: float, u) -> tuple[str, object]:
    name, type_name = command_topic(amplifier)
    return name, fill(getattr(amb_msg, type_name)(**{command_field(amplifier): [float(v) for v in u]}), k, dt)
