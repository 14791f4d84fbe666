"""QoS of the graph's topics.

Reliable: a lost sensor sample or command would stall a lockstep run or skip a control step.
Transient-local with a deep history: a subscriber that matches a few milliseconds late (the
recorder, a slow estimator start) still gets every sample of the run. Depth 1000 covers the
discovery window and lets a subscriber fall far behind without a loss (the plant also holds the
ring for a lagging recorder, see plant_sim). A publish costs about the same at depth 100 and 1000
(bench/publish_cost.py).

Free-running, a loop node subscribes to the loop's topics with LATEST_QOS instead: a reader
history of one sample per topic, so that a node that fell behind takes the newest sample and the
older ones it never took are dropped by the middleware before they cost it a callback. A loop
that cannot keep up then skips samples instead of answering a growing backlog: with deep
readers and ordinary scheduling on 2 cores the sensor-to-command latency of the beam at 1 kHz
grew to 44 ms at the median, 218 ms at p99 (docs/performance.md, run 15). The publishers keep GRAPH_QOS,
so the recorder still gets every sample.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
LATEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The recorder's readers keep every sample until it takes it: a flood on a topic (a stray
# publisher) cannot push the plant's samples out of its history; a reliable writer resends what
# the reader could not take yet from its own history, which the lockstep back-pressure keeps.
RECORDER_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


def loop_input_qos(free_running: bool) -> QoSProfile:
    """QoS of a loop node's subscriptions to the loop's topics (sensors, estimate, command)."""
    return LATEST_QOS if free_running else GRAPH_QOS
