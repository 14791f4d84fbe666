"""QoS of the graph's topics.

Reliable: a lost sensor sample or command would stall a lockstep run or skip a control step.
Transient-local with a deep history: a subscriber that matches a few milliseconds late (the
recorder, a slow estimator start) still gets every sample of the run. Depth 1000 covers the
discovery window and lets the recorder fall up to 1000 samples behind the ring without a loss
(with depth 100 the recorder lost 637 of 21007 samples in bench/graph_ring.py). Depth 1000 costs:
a publish took 45-57 us here against 21-29 us at depth 10-100 (one subscriber in another process).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
