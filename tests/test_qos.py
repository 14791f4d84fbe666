"""The QoS the graph's loop relies on, over real Fast DDS: free-running readers keep only the
newest sample, so a node that fell behind takes that one and never the backlog; lockstep readers
keep every sample."""
from __future__ import annotations

import os
import time

import rclpy

from amb_interfaces import msg as amb_msg
from amb_ros.qos import GRAPH_QOS, loop_input_qos


def received_after_a_backlog(free_running: bool, n: int = 200) -> list[int]:
    """Steps a reader of the given mode takes when `n` samples were published while it was busy."""
    rclpy.init()
    try:
        node = rclpy.create_node(f"qos_probe_{os.getpid()}")
        topic = f"/amb_qos_{os.getpid()}_{int(free_running)}/angle"
        got: list[int] = []
        pub = node.create_publisher(amb_msg.Angle, topic, GRAPH_QOS)
        node.create_subscription(amb_msg.Angle, topic, lambda m: got.append(m.step), loop_input_qos(free_running))
        end = time.monotonic() + 10
        while pub.get_subscription_count() < 1 and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        for k in range(n):                 # the reader's node is not spinning: a backlog builds
            pub.publish(amb_msg.Angle(step=k, angle=[0.0]))
        time.sleep(0.2)
        end = time.monotonic() + 5
        while (not got or got[-1] != n - 1) and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(10):                # anything still queued
            rclpy.spin_once(node, timeout_sec=0.01)
        node.destroy_node()
        return got
    finally:
        rclpy.shutdown()


def test_free_running_reader_takes_the_newest_sample_and_drops_the_backlog():
    got = received_after_a_backlog(free_running=True)
    assert got and got[-1] == 199
    assert len(got) <= 2, got          # the newest (and at most one taken while the burst arrived)


def test_lockstep_reader_takes_every_sample_in_order():
    assert received_after_a_backlog(free_running=False) == list(range(200))
