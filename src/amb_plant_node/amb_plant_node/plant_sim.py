"""plant_sim: the amb_core beam plant as a ROS 2 node.

Lockstep: publish the sensors of sample k (and /clock = k Ts), wait for the command that answers
k, hold it over one sample while the plant integrates, publish k+1. A wall-clock watchdog
re-publishes sample k when its command does not come within `stall_timeout` seconds (DDS was
seen here to stall a ring for 50-250 ms about once per 20-40k steps) and gives up after
`max_stall_retries` re-publications with exit status 3.

Parameters: scenario (YAML path), topic_namespace (/amb), stall_timeout [s], max_stall_retries,
wait_for_subscribers (subscribers of /amb/angle to wait for before sample 0), publish_clock.
"""
from __future__ import annotations

import sys
import time

from rosgraph_msgs.msg import Clock

from amb_core.beam.closed_loop import make_sensors
from amb_core.beam.plant import BeamPlant
from amb_interfaces import msg as amb_msg
from amb_ros.graph_node import GraphNode
from amb_ros.beam_messages import command_field, sensor_messages
from amb_ros.messages import Rejected, checked_values
from amb_ros.node_main import main_for
from amb_ros.qos import GRAPH_QOS
from amb_ros.topics import CLOCK_TOPIC, SENSOR_TOPICS, command_topic

EXIT_STALLED = 3
PROGRESS_PERIOD_S = 2.0


class PlantSimNode(GraphNode):
    def __init__(self):
        super().__init__("plant_sim")
        sc = self.scenario
        self.stall_timeout = self.declare_parameter("stall_timeout", 0.2).value
        self.max_retries = self.declare_parameter("max_stall_retries", 25).value
        self.wait_for = self.declare_parameter("wait_for_subscribers", 1).value
        self.publish_clock = self.declare_parameter("publish_clock", True).value
        self.plant = BeamPlant(sc.rig, sc.amplifier, self.sample_time, sc.plant_substeps)
        self.plant.reset(sc.initial_angle)
        self.sensors = make_sensors(self.design, sc)
        self.last_step = sc.steps
        self.step = -1                 # sample published last; -1 before the start
        self.started = False
        self.retries = 0
        self.last_publish = 0.0
        self.last_progress = time.monotonic()
        self.pubs = {name: self.create_publisher(getattr(amb_msg, t), self.topic(name), GRAPH_QOS)
                     for name, t in SENSOR_TOPICS.items()}
        self.pubs[CLOCK_TOPIC] = self.create_publisher(Clock, CLOCK_TOPIC, GRAPH_QOS)
        cmd_name, cmd_type = command_topic(sc.amplifier)
        self.command_type = getattr(amb_msg, cmd_type)
        self.command_field = command_field(sc.amplifier)
        self.create_subscription(self.command_type, self.topic(cmd_name), self.on_command, GRAPH_QOS)
        self.command_topic = self.topic(cmd_name)
        self.create_timer(0.02, self.watchdog)
        self.outbox: list = []

    def diagnostic_values(self) -> dict[str, str]:
        return {"step": str(self.step), "last_step": str(self.last_step), "mode": "lockstep"}

    def graph_ready(self) -> bool:
        return (self.pubs["angle"].get_subscription_count() >= self.wait_for
                and self.count_publishers(self.command_topic) >= 1)

    def sample_messages(self, k: int) -> list:
        """Messages of sample k, built once (a re-publication sends the same values)."""
        sample = self.plant.sample()
        truth = list(self.plant.state) + list(sample.currents)
        return [(self.pubs[topic], msg) for topic, msg in
                sensor_messages(k, self.sample_time, truth, self.sensors.read(sample), self.publish_clock)]

    def publish_sample(self, k: int) -> None:
        self.step = k
        self.outbox = self.sample_messages(k)
        self.send_outbox()

    def send_outbox(self) -> None:
        for pub, msg in self.outbox:
            pub.publish(msg)
        self.last_publish = time.monotonic()

    def on_command(self, msg) -> None:
        if not self.started or self.exit_code is not None:
            return
        if msg.step != self.step:
            self.counts["stale or duplicate commands"] += 1
            return
        try:
            u = checked_values(getattr(msg, self.command_field), 2, "command")
        except Rejected as exc:
            # the plant holds its sample and waits: the watchdog re-publishes, the controller answers again
            self.reject("commands", str(exc))
            return
        self.retries = 0
        self.plant.step(u)
        if self.step >= self.last_step:
            self.get_logger().info(f"run complete: {self.last_step + 1} samples")
            self.finish(0)
            return
        self.publish_sample(self.step + 1)
        self.report_progress()

    def report_progress(self) -> None:
        now = time.monotonic()
        if now - self.last_progress >= PROGRESS_PERIOD_S:
            self.last_progress = now
            print(f"plant_sim: sample {self.step}/{self.last_step}", file=sys.stderr, flush=True)

    def watchdog(self) -> None:
        if self.exit_code is not None:
            return
        if not self.started:
            if self.graph_ready():
                self.started = True
                self.publish_sample(0)
            return
        if time.monotonic() - self.last_publish < self.stall_timeout:
            return
        self.retries += 1
        self.counts["stall re-publications"] += 1
        if self.retries > self.max_retries:
            self.get_logger().error(f"no command for sample {self.step} after {self.max_retries} re-publications "
                                    f"({self.max_retries * self.stall_timeout:.1f} s): giving up")
            self.finish(EXIT_STALLED)
            return
        self.send_outbox()


main = main_for(PlantSimNode)
