"""The beam graph's messages of one sample, built in one place for the nodes and for the offline
recording (`amb-hil sim --out`), so both write the same topics with the same fields."""
from __future__ import annotations

from array import array
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from rosgraph_msgs.msg import Clock

from amb_core.amplifier import AmplifierMode
from amb_core.beam.plant import TRUE_STATE_NAMES
from amb_core.beam.sensors import BeamReading
from amb_interfaces import msg as amb_msg

from .messages import fill, stamp
from .topics import CLOCK_TOPIC, command_topic


def sensor_messages(k: int, dt: float, truth, reading: BeamReading, clock: bool = True):
    """(topic, message) of sample k in publication order, each built only when asked for, so a
    publisher can send the first ones before the others exist. What the estimator waits for
    (currents, angle) goes first: the ring's critical path carries two messages, not six; then
    the applied voltages, flux densities, ground truth (plant state and true coil currents),
    clock."""
    yield "current", fill(amb_msg.CoilCurrent(current=array("d", reading.currents)), k, dt)
    yield "angle", fill(amb_msg.Angle(angle=array("d", (reading.theta,))), k, dt)
    yield "voltage", fill(amb_msg.CoilVoltage(voltage=array("d", reading.voltages)), k, dt)
    yield "flux_density", fill(amb_msg.FluxDensity(flux_density=array("d", reading.flux_densities)), k, dt)
    yield "sim/true_state", fill(amb_msg.TrueState(state_names=list(TRUE_STATE_NAMES), state=array("d", truth)), k, dt)
    if clock:
        yield CLOCK_TOPIC, Clock(clock=stamp(k, dt))


def estimate_message(k: int, dt: float, estimator: str, state_names, est) -> amb_msg.StateEstimate:
    return fill(amb_msg.StateEstimate(
        estimator=estimator, state_names=list(state_names), state=[float(v) for v in est.state],
        covariance=[] if est.covariance is None else np.asarray(est.covariance).ravel().tolist(),
        innovation=np.asarray(est.innovation, dtype=float).tolist(), nis=float(est.nis)), k, dt)


@dataclass(frozen=True)
class CommandSpec:
    """What carries the amplifier command of a scenario: topic (relative name), message class, array field."""
    topic: str
    msg_class: type
    field: str


@lru_cache(maxsize=None)
def command_spec(amplifier: AmplifierMode) -> CommandSpec:
    name, type_name = command_topic(amplifier)
    return CommandSpec(name, getattr(amb_msg, type_name), "voltage" if amplifier is AmplifierMode.VOLTAGE else "current")


def command_field(amplifier: AmplifierMode) -> str:
    return command_spec(amplifier).field


def command_message(amplifier: AmplifierMode, k: int, dt: float, u) -> tuple[str, object]:
    spec = command_spec(amplifier)
    return spec.topic, fill(spec.msg_class(**{spec.field: [float(v) for v in u]}), k, dt)
