"""Estimator node of AMB HIL (thin rclpy adapter over amb_core)."""
