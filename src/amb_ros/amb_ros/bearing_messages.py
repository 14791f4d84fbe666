"""The bearing graph's messages of one sample (paper 002 rigs): arrays with one entry per axis,
in the order of the scenario's `axes`. Built in one place for the plant node and the controller
node (and any offline recording), so all write the same topics with the same fields."""
from __future__ import annotations

from array import array

from rosgraph_msgs.msg import Clock

from amb_core.hybrid.plant import AxisSample
from amb_interfaces import msg as amb_msg

from .messages import fill, stamp
from .topics import CLOCK_TOPIC

FRAME_ID = "rotor"


def sensor_messages(k: int, dt: float, state_names, truth, readings: list[AxisSample], clock: bool = True):
    """(topic, message) of sample k in publication order, each built only when asked for: what
    the controller waits for (position, flux density, current) first, then the applied voltages,
    the ground truth and the clock."""
    yield "position", fill(amb_msg.Position(position=array("d", (r.position for r in readings))), k, dt, FRAME_ID)
    yield "flux_density", fill(amb_msg.FluxDensity(flux_density=array("d", (r.flux_density for r in readings))), k, dt,
                               FRAME_ID)
    yield "current", fill(amb_msg.CoilCurrent(current=array("d", (r.current for r in readings))), k, dt, FRAME_ID)
    yield "voltage", fill(amb_msg.CoilVoltage(voltage=array("d", (r.voltage for r in readings))), k, dt, FRAME_ID)
    yield "sim/true_state", fill(amb_msg.TrueState(state_names=list(state_names), state=array("d", truth)), k, dt, FRAME_ID)
    if clock:
        yield CLOCK_TOPIC, Clock(clock=stamp(k, dt))


def command_message(k: int, dt: float, u) -> amb_msg.VoltageCommand:
    """The converter commands u* [V] of sample k, one per axis."""
    return fill(amb_msg.VoltageCommand(voltage=[float(v) for v in u]), k, dt, FRAME_ID)
