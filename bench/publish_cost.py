"""Cost of one rclpy publish by history depth: the QoS choice of amb_ros.qos.GRAPH_QOS.

One publisher (this process) and one raw subscriber in another process, reliable and
transient-local like the graph's topics; an Angle message; 6000 publishes per depth, paced so
the subscriber keeps up. Prints microseconds per publish for each depth, in one run.

    ./amb-hil bench            (or: python bench/publish_cost.py inside the environment)
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from amb_interfaces import msg as amb_msg  # noqa: E402

DEPTHS = (10, 100, 1000)
COUNT = 6000


def qos(depth: int) -> QoSProfile:
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def subscriber(topic: str, depth: int, seconds: float) -> None:
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))   # ended by the measuring process
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("publish_cost_sub")
    node.create_subscription(amb_msg.Angle, topic, lambda data: None, qos(depth), raw=True)
    end = time.monotonic() + seconds
    while time.monotonic() < end and not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "sub":
        subscriber(sys.argv[2], int(sys.argv[3]), 30.0)
        return 0
    rclpy.init()
    node = rclpy.create_node("publish_cost_pub")
    print(f"us per publish, reliable transient-local, 1 subscriber in another process, {COUNT} publishes", flush=True)
    for depth in DEPTHS:
        topic = f"/bench_publish_{os.getpid()}_{depth}"
        sub = subprocess.Popen([sys.executable, __file__, "sub", topic, str(depth)], env=dict(os.environ))
        pub = node.create_publisher(amb_msg.Angle, topic, qos(depth))
        while pub.get_subscription_count() < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        msg = amb_msg.Angle(angle=[1.0])
        busy = 0.0
        for k in range(COUNT):
            msg.step = k
            t0 = time.perf_counter()
            pub.publish(msg)
            busy += time.perf_counter() - t0
            if k % 50 == 49:
                time.sleep(0.002)     # let the subscriber drain: measure publishing, not back-pressure
        print(f"  depth {depth:5d}: {busy / COUNT * 1e6:6.1f}", flush=True)
        node.destroy_publisher(pub)
        sub.terminate()
        sub.wait(timeout=20)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
