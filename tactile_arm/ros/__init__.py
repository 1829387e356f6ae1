"""ROS 2 glue shared by the nodes: parameters, conversions, diagnostics, QoS, process set-up."""
