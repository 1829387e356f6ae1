"""Evaluation metrics (paper 001, Sec. IV-B, Table I): pure numpy, no rclpy."""

from tactile_arm.metrics.collision import (
    aggregate, collision_metrics, CollisionMetrics, summarize_trials)

__all__ = ['CollisionMetrics', 'aggregate', 'collision_metrics', 'summarize_trials']
