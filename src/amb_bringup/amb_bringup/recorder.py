"""recorder: every topic of a beam graph, byte for byte, into one rosbag2-layout .mcap.

Subscribes with raw=True (the serialized CDR as it arrived, never re-serialized), reliable and
transient-local like the graph's publishers. A topic is registered in the file at its first
message, with the QoS its publishers offer and their type hash, as `ros2 bag record` does.
The run's scenario file (and the files it names) and the project version go into the bag.

Parameters: out (path of the .mcap), topic_namespace (/amb), scenario (YAML path, attached).
"""
from __future__ import annotations

import importlib
import time
from pathlib import Path

from rclpy.node import Node

from amb_ros.node_main import main_for
from amb_ros.qos import DIAGNOSTICS_QOS, GRAPH_QOS
from amb_ros.topics import DIAGNOSTICS_TOPIC, graph_topics

from .bag import BagWriter, type_hash_string
from .run_config import run_custom_data, run_attachments

DRAIN_IDLE_S = 0.3


def message_class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class RecorderNode(Node):
    def __init__(self):
        super().__init__("recorder")
        out = Path(self.declare_parameter("out", "runs/run.mcap").value)
        namespace = self.declare_parameter("topic_namespace", "/amb").value
        scenario = self.declare_parameter("scenario", "").value
        out.parent.mkdir(parents=True, exist_ok=True)
        self.writer = BagWriter(out, custom_data=run_custom_data(scenario))
        for name, data in run_attachments(scenario):
            self.writer.attach(name, data)
        self.exit_code = None
        self.types = graph_topics(namespace)
        self.registered: set[str] = set()
        self.last_message = time.monotonic()
        for topic, type_name in self.types.items():
            qos = DIAGNOSTICS_QOS if topic == DIAGNOSTICS_TOPIC else GRAPH_QOS
            self.create_subscription(message_class(type_name), topic, self._callback(topic), qos, raw=True)

    def _callback(self, topic: str):
        def on_message(data: bytes) -> None:
            if topic not in self.registered:
                infos = self.get_publishers_info_by_topic(topic)
                self.writer.add_topic(topic, self.types[topic], qos_profiles=[i.qos_profile for i in infos],
                                      type_hash=type_hash_string(infos[0].topic_type_hash) if infos else "")
                self.registered.add(topic)
            now = time.time_ns()
            self.writer.write(topic, data, now, now)
            self.last_message = time.monotonic()
        return on_message

    def drain(self, executor) -> None:
        """Take what is still in flight: spin until the graph has been quiet for a moment."""
        while time.monotonic() - self.last_message < DRAIN_IDLE_S:
            executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.writer.close()


main = main_for(RecorderNode)
