"""Kalman filters: the EKF on a linear model is the linear Kalman filter (filterpy as the
independent reference); covariance stays symmetric positive definite; the steady-state
filter's gain is the limit of the time-varying one."""
from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

from amb_core.beam.design import design_beam, load_setup
from amb_core.beam.rig import load_beam_rig
from amb_core.estimators import ExtendedKalmanFilter
from helpers import RIG, SETUPS


def linear_beam(setup="current4"):
    d = design_beam(load_beam_rig(RIG), load_setup(SETUPS, setup))
    return d, d.Ad, d.Bd, d.model.C, d.Q * d.sample_time, d.R / d.sample_time


def test_ekf_on_a_linear_model_equals_filterpy_kalman_filter():
    d, Ad, Bd, C, Qd, Rd = linear_beam()
    n, m = Bd.shape
    rng = np.random.default_rng(7)
    x0 = np.array([2e-3, 0.0, 0.1, -0.1])
    P0 = np.diag([1e-6, 1e2, 1e-2, 1e-2])
    ekf = ExtendedKalmanFilter(lambda x, u: (Ad @ x + Bd @ u, Ad), lambda x: (C @ x, C), Qd, Rd, x0, P0)
    kf = KalmanFilter(dim_x=n, dim_z=C.shape[0], dim_u=m)
    kf.x, kf.P, kf.F, kf.B, kf.H, kf.Q, kf.R = x0.copy(), P0.copy(), Ad, Bd, C, Qd, Rd
    x_true = np.array([1.5e-3, 5.0, 0.05, -0.02])
    u = np.zeros(m)
    for k in range(300):
        y = C @ x_true + rng.standard_normal(C.shape[0]) * np.sqrt(np.diag(Rd))
        if k:
            kf.predict(u=u)
        kf.update(y)
        est = ekf.step(y, u)
        # the filters differ only in how they solve with S (Cholesky vs inverse): roundoff level
        np.testing.assert_allclose(est.state, kf.x, rtol=1e-5, atol=1e-12)
        np.testing.assert_allclose(est.covariance, kf.P, rtol=1e-5, atol=1e-18)
        u = -d.K @ est.state
        x_true = Ad @ x_true + Bd @ u


def test_covariance_stays_symmetric_positive_definite_and_gain_converges_to_steady_state():
    d, Ad, Bd, C, Qd, Rd = linear_beam()
    ekf = ExtendedKalmanFilter(lambda x, u: (Ad @ x + Bd @ u, Ad), lambda x: (C @ x, C), Qd, Rd,
                               np.zeros(4), np.diag([1e-4, 1e4, 1.0, 1.0]))
    for _ in range(4000):
        est = ekf.step(np.zeros(3), np.zeros(2))
        P = est.covariance
        assert np.array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0.0
    # posterior P and steady-state prior P_prior: P_prior = Ad P Ad^T + Qd at the fixed point
    np.testing.assert_allclose(Ad @ ekf.P @ Ad.T + Qd, d.P_prior, rtol=1e-5)
