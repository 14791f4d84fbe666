"""controller: amb_core's LQ state feedback as a ROS 2 node.

Answers the state estimate of sample k with the amplifier command of sample k (same `step`),
following the scenario's reference schedule. An estimate with the wrong state count or a
NaN/Inf entry is rejected and counted, and the command for that sample is the safe command
(the bias operating point), never a value computed from bad data. The same estimate again
(a re-published sample) gets the same command again.

With `estimate_timeout` > 0 (free-running), an estimate that is older than that many seconds of
wall time makes the controller publish the safe command, once per timeout, until estimates
come again.

Parameters (besides those of every graph node, amb_ros.graph_node): estimate_timeout [s] (0 = off).
"""
from __future__ import annotations

import time

from amb_core.beam.closed_loop import make_controller
from amb_core.beam.scenario import latest_change
from amb_interfaces import msg as amb_msg
from amb_ros.beam_messages import command_message
from amb_ros.graph_node import GraphNode
from amb_ros.messages import Rejected, checked_values
from amb_ros.node_main import main_for
from amb_ros.qos import GRAPH_QOS


class ControllerNode(GraphNode):
    def __init__(self):
        super().__init__("controller")
        self.controller = make_controller(self.design, self.scenario)
        self.reference_changes = self.scenario.reference_changes()
        self.states = self.design.model.A.shape[0]
        self.pub = self.create_publisher(self.command.msg_class, self.topic(self.command.topic), GRAPH_QOS)
        self.create_subscription(amb_msg.StateEstimate, self.topic("state_estimate"), self.on_estimate, GRAPH_QOS)
        self.next_step = 0
        self.estimate_timeout = float(self.declare_parameter("estimate_timeout", 0.0).value)
        self.last_estimate = time.monotonic()
        if self.estimate_timeout > 0:
            self.create_timer(self.estimate_timeout, self.check_stale)

    def check_stale(self) -> None:
        if self.next_step == 0 or time.monotonic() - self.last_estimate < self.estimate_timeout:
            return
        self.counts["safe commands (stale estimate)"] += 1
        _, out = command_message(self.scenario.amplifier, self.next_step, self.sample_time, self.safe_command)
        self.pub.publish(out)

    def diagnostic_values(self) -> dict[str, str]:
        return {"next_step": str(self.next_step), "reference": f"{self.controller.reference:.6g}"}

    def on_estimate(self, msg) -> None:
        k = msg.step
        self.last_estimate = time.monotonic()
        if k < self.next_step:
            if not self.answer_again(k, self.pub, "duplicate estimates"):
                self.reject("estimates", f"estimate: step {k} is in the past (next {self.next_step})")
            return
        reference = latest_change(self.reference_changes, self.next_step, k)   # skipped samples' changes too
        if reference is not None:
            self.controller.set_reference(reference)
        try:
            x_hat = checked_values(msg.state, self.states, "estimate")
            u = self.controller.command(x_hat)
        except Rejected as exc:
            self.reject("estimates", str(exc))
            u = self.safe_command
            self.counts["safe commands"] += 1
        _, out = command_message(self.scenario.amplifier, k, self.sample_time, u)
        self.pub.publish(out)
        self.remember_answer(k, out)
        self.next_step = k + 1


main = main_for(ControllerNode)
