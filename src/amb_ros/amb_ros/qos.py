"""QoS of the graph's topics.

Reliable: a lost sensor sample or command would stall a lockstep run or skip a control step.
Transient-local with a deep history: a subscriber that matches a few milliseconds late (the
recorder, a slow estimator start) still gets every sample of the run. Depth 1000 covers the
discovery window; in lockstep only one or two samples are ever in flight.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

GRAPH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
