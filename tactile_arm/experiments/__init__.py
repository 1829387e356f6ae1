"""Batch experiments over the algorithm modules (no ROS)."""
