"""Topic contract of the beam graph (docs/topics.md): names under a configurable namespace, types."""
from __future__ import annotations

from amb_core.amplifier import AmplifierMode

DEFAULT_NAMESPACE = "/amb"

SENSOR_TOPICS = {  # relative name -> amb_interfaces type
    "angle": "Angle",
    "current": "CoilCurrent",
    "flux_density": "FluxDensity",
    "voltage": "CoilVoltage",
    "sim/true_state": "TrueState",
}
ESTIMATE_TOPIC = ("state_estimate", "StateEstimate")
COMMAND_TOPICS = {"voltage_command": "VoltageCommand", "current_reference": "CurrentReference"}
CLOCK_TOPIC, CLOCK_TYPE = "/clock", "rosgraph_msgs/msg/Clock"
# std_msgs/Int64: the last sample the recorder has written on every per-sample topic (-1: none)
RECORDER_PROGRESS_TOPIC = "recorder/progress"
DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE = "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"


def command_topic(amplifier: AmplifierMode) -> tuple[str, str]:
    """Voltage amplifiers take /amb/voltage_command, current amplifiers /amb/current_reference."""
    name = "voltage_command" if amplifier is AmplifierMode.VOLTAGE else "current_reference"
    return name, COMMAND_TOPICS[name]


def full_name(namespace: str, relative: str) -> str:
    return relative if relative.startswith("/") else f"{namespace.rstrip('/')}/{relative}"


def sample_topics(namespace: str) -> list[str]:
    """Topics that carry one message per sample (sensors, estimate, commands)."""
    names = list(SENSOR_TOPICS) + [ESTIMATE_TOPIC[0]] + list(COMMAND_TOPICS)
    return [full_name(namespace, n) for n in names]


def graph_topics(namespace: str) -> dict[str, str]:
    """Every topic of a beam graph run -> full type name, as the recorder records them."""
    topics = {full_name(namespace, n): f"amb_interfaces/msg/{t}" for n, t in SENSOR_TOPICS.items()}
    topics[full_name(namespace, ESTIMATE_TOPIC[0])] = f"amb_interfaces/msg/{ESTIMATE_TOPIC[1]}"
    for n, t in COMMAND_TOPICS.items():
        topics[full_name(namespace, n)] = f"amb_interfaces/msg/{t}"
    topics[CLOCK_TOPIC] = CLOCK_TYPE
    topics[DIAGNOSTICS_TOPIC] = DIAGNOSTICS_TYPE
    return topics
