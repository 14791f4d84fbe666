"""Numerical core of AMB HIL: magnetic-bearing physics, linear design, estimators, controllers, offline closed loop and metrics. Python (the per-sample kernels compiled with numba), no ROS import."""

__version__ = "0.1.0"
