"""ROS glue shared by the AMB HIL nodes: topic names, QoS, parameters, message conversion, the node main loop."""
