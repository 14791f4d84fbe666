"""QoS of the graph's topics.

Reliable: a lost sensor sample or command would stall a lockstep run or skip a control step.
Transient-local with a deep history: a subscriber that matches a few milliseconds late (the
recorder, a slow estimator start) still gets every sample of the run. Depth 1000 covers the
discovery window and lets a subscriber fall far behind without a loss (the plant also holds the
ring for a lagging recorder, see plant_sim). A publish costs about the same at depth 100 and 1000
(bench/publish_cost.py).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
