"""The beam's estimators (paper 000 §2.2, §4): steady-state linearised Kalman filter and the EKF
with the saturation model (eq. (4)) or the classical model (eq. (5)); for flux control (§2.1.3)
also the flux observer of eq. (15) (beam.flux_observer).

Every estimator reports the state of its design's configuration in absolute SI units:
(theta, theta_dot) for current2, (theta, theta_dot, i1, i2) for current4 and voltage,
(theta, theta_dot, Phi1, Phi2) for flux, with the covariance in those coordinates. The EKFs of
current4/voltage/flux run on flux states internally (their currents follow from eq. (13)): for
current4 and voltage they map state and covariance through the Jacobian of eq. (13), for flux
the design coordinates are their own states and they report them as they are. Their noise
intensities come from the design in its coordinates and go the other way (for flux: unchanged).

Discretisation of the EKF process, eq. (17): explicit Euler x+ = x + Ts f(x, u), so its exact
Jacobian is F = I + Ts df/dx (first-order series expansion). Noise intensities of the design
are sampled as for the steady-state filter (amb_core.design.sampled_noise).
"""
from __future__ import annotations

import numpy as np

from ..amplifier import AmplifierMode
from ..design import sampled_noise
from ..compiled import kernel
from ..estimators import Estimate, ExtendedKalmanFilter, SteadyStateKalmanFilter
from .design import BeamDesign
from .flux_observer import flux_observer_of
from .linear import DESIGN_COORDINATES, amplifier_of, command_offset, flux_to_current_coordinates, flux_to_current_transform
from .models import AngleStateModel, FluxStateModel, flux_state_output_with_jacobian

ESTIMATORS = ("steady_state", "ekf_saturation", "ekf_classical")    # every configuration has these
FLUX_ESTIMATORS = ("flux_observer",)                                  # and configuration flux this one too
ALL_ESTIMATORS = ESTIMATORS + FLUX_ESTIMATORS


def estimators_for(configuration: str) -> tuple[str, ...]:
    """The estimators a design of this configuration can run."""
    return ALL_ESTIMATORS if configuration == "flux" else ESTIMATORS


@kernel
def flux_to_current_estimate(x, P, model, circuit, segments):
    """A FluxStateModel estimate (x, P) in current coordinates (theta, theta_dot, i1, i2): the
    currents from eq. (13), the covariance through its Jacobian T (linear.flux_to_current_transform)."""
    y, C = flux_state_output_with_jacobian(x, model, circuit, segments)
    T = flux_to_current_transform(C)
    return np.array([x[0], x[1], y[1], y[2]]), np.dot(np.dot(T, P), T.T)


class BeamEstimator:
    """Adapter: measurement + previous amplifier command in, design-coordinate estimate out."""

    def __init__(self, name: str, design: BeamDesign, amplifier: AmplifierMode, first_measurement):
        self.name, self.design, self.amplifier = name, design, amplifier
        self.state_names = design.model.state_names
        m = design.model
        dt = design.sample_time
        x0 = m.x_op.copy()
        x0[0] = float(first_measurement[0])
        self._to_design = None
        # command sent to the amplifier -> input of the design model (the flux-state EKFs take the command itself)
        self._command_offset = command_offset(design.rig, m, amplifier)
        configuration = design.setup.configuration
        if name not in estimators_for(configuration):
            raise ValueError(f"unknown estimator {name!r} for configuration {configuration}")
        if name == "steady_state":
            self.filter = SteadyStateKalmanFilter(design.Ad, design.Bd, m.C, design.M, m.x_op, m.u_op, m.y_op, x0)
            return
        if name == "flux_observer":     # takes the voltage command itself
            self.filter = flux_observer_of(design, x0[0])
            self._command_offset = np.zeros(2)
            return
        circuit = design.rig.circuit(saturating=(name == "ekf_saturation"))
        coordinates = DESIGN_COORDINATES[configuration]
        if coordinates == "angle":
            model = AngleStateModel(design.rig, circuit)
            Q, P0 = design.Q, design.P_prior
        else:
            model = FluxStateModel(design.rig, circuit, amplifier_of(configuration))
            if coordinates == "current":     # design coordinates -> the EKF's flux states, at its own bias point
                x_flux_op = np.array(model.equilibrium(0.0, (design.rig.bias_current,) * 2))
                T_inv = np.linalg.inv(flux_to_current_coordinates(model, x_flux_op))
                Q, P0 = T_inv @ design.Q @ T_inv.T, T_inv @ design.P_prior @ T_inv.T
                self._to_design = model
            else:                            # flux: the design coordinates are the EKF's states
                Q, P0 = design.Q, design.P_prior
            x0 = np.array(model.equilibrium(x0[0], (design.rig.bias_current,) * 2))
            self._command_offset = np.zeros(2)
        eye = np.eye(len(model.state_names))

        def propagate(x, u):
            xs, us = x.tolist(), u.tolist()     # Python floats: see models.py
            A, _ = model.jacobians(xs, us)
            return x + dt * np.asarray(model.derivative(xs, us)), eye + dt * A

        self.filter = ExtendedKalmanFilter(propagate, model.output_with_jacobian, *sampled_noise(Q, design.R, dt), x0, P0)
        if self._to_design is not None:     # loaded (or compiled) now, not in the first sample
            self._to_current = flux_to_current_estimate.compiled()
            self._model_tuples = (model.constants, circuit.constants, circuit.segments)
            self._to_current(self.filter.x, self.filter.P, *self._model_tuples)

    def _input(self, command) -> np.ndarray:
        return np.asarray(command, float) - self._command_offset

    def step(self, measurement, previous_command) -> Estimate:
        """Estimate of sample k from its measurement and the command of sample k-1 (the first
        call only corrects)."""
        return self._in_design_coordinates(self.filter.step(np.asarray(measurement, float), self._input(previous_command)))

    def predict(self, previous_command) -> None:
        """First half of `step`: propagate with the command held over the last sample (for the
        EKFs also the gain and covariance of the coming correction, see ExtendedKalmanFilter)."""
        self.filter.predict(self._input(previous_command))

    def correct(self, measurement) -> Estimate:
        """Second half of `step`: correct with the measurement of this sample."""
        return self._in_design_coordinates(self.filter.correct(np.asarray(measurement, float)))

    def _in_design_coordinates(self, est: Estimate) -> Estimate:
        if self._to_design is None:
            return est
        x, P = self._to_current(est.state, est.covariance, *self._model_tuples)
        return Estimate(x, P, est.innovation, est.nis)
