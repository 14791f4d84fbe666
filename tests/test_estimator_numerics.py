"""An estimator must never die of its numerics: a skipped sample does not need a positive
definite innovation covariance, a filter that went too long without measurements restarts, and
whatever still fails resets the filter instead of raising."""
from __future__ import annotations

import numpy as np
import pytest

from amb_core.beam.design import design_beam
from amb_core.beam.estimation import SKIP_ERROR_GROWTH, BeamEstimator, GuardedEstimator, max_skipped_samples
from amb_core.beam.linear import operating_command
from amb_core.beam.scenario import load_beam_scenario
from amb_core.beam.sensors import measurement_vector
from amb_core.estimators import ExtendedKalmanFilter
from helpers import CONFIG

VOLTAGE = load_beam_scenario(CONFIG / "scenarios" / "beam_voltage.yaml")


@pytest.fixture(scope="module")
def design():
    return design_beam(VOLTAGE.rig, VOLTAGE.setup)


def measurement(design, angle, currents=(2.0, 2.0)):
    return measurement_vector(angle, list(currents), design.model.C.shape[0])


def test_a_prediction_for_a_skipped_sample_does_not_need_a_positive_definite_innovation_covariance():
    """A linear 1-state filter whose prior makes S = C P C^T + R = -1 + 0.5 < 0: a measured
    prediction must refuse it (no Cholesky factor exists), a skipped one must not care."""
    ekf = ExtendedKalmanFilter(lambda x, u: (x, np.eye(1)), lambda x: (x.copy(), np.eye(1)),
                               Qd=np.zeros((1, 1)), Rd=np.full((1, 1), 0.5), x0=[0.0], P0=[[1.0]])
    ekf.P = np.array([[-1.0]])
    ekf.predict([0.0], measured=False)
    ekf.skip()
    assert ekf.P[0, 0] == -1.0           # F P F^T + Q with F = 1, Q = 0
    with pytest.raises(np.linalg.LinAlgError):
        ekf.predict([0.0])


def test_the_skip_bound_is_where_the_open_loop_error_would_grow_a_thousandfold(design):
    """The bound comes from the continuous model's fastest unstable pole; the ZOH model's
    spectral radius (e^{p Ts}, computed independently as design.Ad) gives the same count."""
    n = max_skipped_samples(design)
    rho = max(abs(np.linalg.eigvals(design.Ad)))
    assert rho ** n <= SKIP_ERROR_GROWTH * (1 + 1e-9) < rho ** (n + 2)
    assert n > 10          # a few dropped samples never restart the filter


def test_an_unguarded_ekf_dies_after_a_long_skip_and_the_guarded_one_restarts(design):
    """Without measurements the saturation EKF's prediction of the unstable beam overflows
    (a long free-running skip); the plain filter then raises on its next correction, the
    guarded one restarts once the bound is passed and estimates the next sample."""
    bias = [float(v) for v in operating_command(VOLTAGE.rig, VOLTAGE.amplifier)]
    y = measurement(design, 1e-3)
    plain = BeamEstimator("ekf_saturation", design, VOLTAGE.amplifier, y)
    plain.correct(y)
    with np.errstate(all="ignore"):
        for _ in range(20_000):
            plain.predict(bias, measured=False)
            plain.skip()
        with pytest.raises(np.linalg.LinAlgError):
            plain.predict(bias)
            plain.correct(y)
    guarded = GuardedEstimator("ekf_saturation", design, VOLTAGE.amplifier)
    assert guarded.correct(y) is not None
    for _ in range(20_000):
        guarded.predict(bias, measured=False)
        guarded.skip()
    assert guarded.resets == 1 and "without a measurement" in guarded.last_fault
    guarded.predict(bias)
    est = guarded.correct(y)
    assert est is not None and np.all(np.isfinite(est.state)) and np.all(np.isfinite(est.covariance))


@pytest.mark.parametrize("name", ["ekf_saturation", "ekf_classical", "steady_state"])
def test_a_guarded_estimator_never_raises_on_skips_saturated_samples_and_outliers(design, name):
    """Long and short skip sequences, commands at and far past the DC link, measurements on
    the stops, with the iron deep in saturation and absurd outliers, in a random order: no call
    raises, and every estimate it gives is finite."""
    rng = np.random.default_rng(7)
    guarded = GuardedEstimator(name, design, VOLTAGE.amplifier)
    stop = VOLTAGE.rig.touchdown_angle
    udc = VOLTAGE.rig.dc_link_voltage
    ys = [measurement(design, a, c) for a, c in
          ((stop, (2.0, 2.0)), (-stop, (40.0, 0.0)), (0.0, (60.0, 60.0)), (1e6, (-1e6, 1e6)), (-1e-9, (1e-12, 0.0)))]
    estimates = 0
    with np.errstate(all="ignore"):
        for _ in range(400):
            u = list(rng.choice([-1.0, 1.0, 1e6], size=2) * udc)
            if rng.random() < 0.3:
                for _ in range(int(rng.integers(1, 3 * guarded.max_skipped))):
                    guarded.predict(u, measured=False)
                    guarded.skip()
            guarded.predict(u)
            est = guarded.correct(ys[int(rng.integers(len(ys)))])
            if est is not None:
                estimates += 1
                assert np.all(np.isfinite(est.state))
    assert estimates > 100
