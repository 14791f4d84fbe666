"""State estimators with one runtime interface: `step(measurement, previous_command) -> Estimate`."""
from .kalman import Estimate, ExtendedKalmanFilter, SteadyStateKalmanFilter

__all__ = ["Estimate", "ExtendedKalmanFilter", "SteadyStateKalmanFilter"]
