"""Kalman filters: the EKF on a linear model is the linear Kalman filter (filterpy as the
independent reference); covariance stays symmetric positive definite; the steady-state
filter's gain is the limit of the time-varying one."""
from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from amb_core.amplifier import AmplifierMode
from amb_core.beam.design import design_beam, load_setup
from amb_core.beam.rig import load_beam_rig
from amb_core.estimators import ExtendedKalmanFilter
from helpers import RIG, SETUPS


def linear_beam(setup="current4"):
    d = design_beam(load_beam_rig(RIG), load_setup(SETUPS, setup))
    # C-ordered, as the beam's own process models return F (the EKF's kernels are compiled for that layout)
    return d, np.ascontiguousarray(d.Ad), d.Bd, d.model.C, d.Q * d.sample_time, d.R / d.sample_time


def ekf_and_filterpy(Ad, Bd, C, Qd, Rd, x0, P0):
    """Our EKF on the linear model x+ = Ad x + Bd u, y = C x, and filterpy's KalmanFilter on the same."""
    ekf = ExtendedKalmanFilter(lambda x, u: (Ad @ x + Bd @ u, Ad), lambda x: (C @ x, C), Qd, Rd, x0, P0)
    kf = KalmanFilter(dim_x=Ad.shape[0], dim_z=C.shape[0], dim_u=Bd.shape[1])
    kf.x, kf.P, kf.F, kf.B, kf.H, kf.Q, kf.R = x0.copy(), P0.copy(), Ad, Bd, C, Qd, Rd
    return ekf, kf


def test_ekf_on_a_linear_model_equals_filterpy_kalman_filter():
    d, Ad, Bd, C, Qd, Rd = linear_beam()
    m = Bd.shape[1]
    rng = np.random.default_rng(7)
    x0 = np.array([2e-3, 0.0, 0.1, -0.1])
    P0 = np.diag([1e-6, 1e2, 1e-2, 1e-2])
    ekf, kf = ekf_and_filterpy(Ad, Bd, C, Qd, Rd, x0, P0)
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


def test_predict_and_correct_halves_each_equal_filterpy_predict_and_update():
    """The estimator node runs the two halves at different times (the prediction as soon as the
    command is in): each half on its own must be the textbook step."""
    d, Ad, Bd, C, Qd, Rd = linear_beam("voltage")
    x0, P0 = np.array([1e-3, 0.0, 1e-5, -1e-5]), np.diag([1e-6, 1e2, 1e-8, 1e-8])
    ekf, kf = ekf_and_filterpy(Ad, Bd, C, Qd, Rd, x0, P0)
    assert (kf.dim_x, kf.dim_z, kf.dim_u) == (4, 3, 2)
    rng = np.random.default_rng(3)
    for _ in range(50):
        u = rng.standard_normal(2)
        ekf.predict(u)
        kf.predict(u=u)
        np.testing.assert_allclose(ekf.x, kf.x, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(ekf.P, kf.P, rtol=1e-9, atol=1e-24)
        y = C @ kf.x + rng.standard_normal(3) * np.sqrt(np.diag(Rd))
        est = ekf.correct(y)
        kf.update(y)
        np.testing.assert_allclose(est.state, kf.x, rtol=1e-5, atol=1e-12)


def test_a_second_correction_without_prediction_uses_the_corrected_covariance():
    """`predict` prepares the gain of the next correction; a correction that follows another
    one (two measurements of one sample) must not reuse it: it is filterpy's second update."""
    d, Ad, Bd, C, Qd, Rd = linear_beam("voltage")
    x0, P0 = np.array([1e-3, 0.0, 1e-5, -1e-5]), np.diag([1e-6, 1e2, 1e-8, 1e-8])
    ekf, kf = ekf_and_filterpy(Ad, Bd, C, Qd, Rd, x0, P0)
    rng = np.random.default_rng(5)
    for _ in range(10):
        u = rng.standard_normal(2)
        ekf.predict(u)
        kf.predict(u=u)
        for _ in range(2):
            y = C @ kf.x + rng.standard_normal(3) * np.sqrt(np.diag(Rd))
            est = ekf.correct(y)
            kf.update(y)
            np.testing.assert_allclose(est.state, kf.x, rtol=1e-5, atol=1e-12)
            np.testing.assert_allclose(est.covariance, kf.P, rtol=1e-5, atol=1e-24)


def test_beam_estimators_split_into_predict_and_correct_give_the_offline_step_bit_for_bit():
    """What makes a lockstep graph run equal `amb-hil sim`: the node's predict-then-correct is
    the same arithmetic in the same order as the offline loop's step."""
    from amb_core.beam.estimation import BeamEstimator, estimators_for
    from amb_core.beam.linear import operating_command
    for setup in ("current2", "voltage", "flux"):
        d = design_beam(load_beam_rig(RIG), load_setup(SETUPS, setup))
        amplifier = {"current2": AmplifierMode.IDEAL_CURRENT, "voltage": AmplifierMode.VOLTAGE,
                     "flux": AmplifierMode.VOLTAGE}[setup]
        rng = np.random.default_rng(11)
        u0 = np.asarray(operating_command(d.rig, amplifier), float)
        y0 = d.model.y_op + np.concatenate([[1e-3], np.zeros(d.model.C.shape[0] - 1)])
        for name in estimators_for(setup):
            whole, split = (BeamEstimator(name, d, amplifier, y0) for _ in range(2))
            for k in range(20):
                y = y0 + 1e-4 * rng.standard_normal(y0.size)
                u = u0 * (1.0 + 0.01 * rng.standard_normal(2))
                a = whole.step(y, u)
                if k:
                    split.predict(u)
                b = split.correct(y)
                assert np.array_equal(a.state, b.state) and a.nis == b.nis, (setup, name, k)


def test_correction_rejects_an_innovation_covariance_that_is_not_positive_definite():
    """The one factorisation of S is also the check: an indefinite S raises rather than giving a gain."""
    C = np.array([[1.0, 0.0], [0.0, 1.0]])
    ekf = ExtendedKalmanFilter(lambda x, u: (x, np.eye(2)), lambda x: (C @ x, C), np.eye(2),
                               np.diag([1.0, -3.0]), np.zeros(2), np.eye(2))   # S = P + Rd = diag(2, -2)
    with pytest.raises(np.linalg.LinAlgError):
        ekf.correct(np.zeros(2))


def test_cholesky_factor_is_lapacks_and_reports_the_first_pivot_that_is_not_positive():
    """The kernels' written-out factorisation against LAPACK's dpotrf (scipy): the same lower
    factor of random SPD matrices of the sizes of S, and the same `info` for indefinite ones."""
    from scipy.linalg.lapack import dpotrf
    from amb_core.small_linalg import cholesky_factor, cholesky_solve
    rng = np.random.default_rng(5)
    for n in (1, 2, 3):
        for _ in range(20):
            a = rng.standard_normal((n, n))
            S = a @ a.T + 0.1 * np.eye(n)
            L, info = cholesky_factor(S)
            reference, reference_info = dpotrf(S, lower=1)
            assert info == reference_info == 0
            np.testing.assert_allclose(L, np.tril(reference), rtol=1e-12, atol=0)
            b = rng.standard_normal(n)
            np.testing.assert_allclose(cholesky_solve(L, b), np.linalg.solve(S, b), rtol=1e-9)
        S = np.eye(n)
        S[-1, -1] = -2.0 if n > 1 else -1.0
        assert cholesky_factor(S)[1] == dpotrf(S, lower=1)[1] == n
        assert cholesky_factor(np.full((n, n), np.nan))[1] == 1


@pytest.mark.parametrize("setup, amplifier", [("current2", AmplifierMode.IDEAL_CURRENT),
                                              ("current4", AmplifierMode.CURRENT),
                                              ("voltage", AmplifierMode.VOLTAGE)])
def test_compiled_ekfs_equal_their_python_code(setup, amplifier, monkeypatch):
    """The beam EKFs with every kernel (process and measurement models, covariance algebra,
    correction with its map to current coordinates) compiled, and with the kernels' own Python
    code run by the interpreter: bit for bit (numba compiles without fast-math), over a run that
    leaves the operating point far enough to cross segments of the BH curve."""
    from amb_core import compiled
    from amb_core.beam.estimation import BeamEstimator
    from amb_core.beam.linear import operating_command
    d = design_beam(load_beam_rig(RIG), load_setup(SETUPS, setup))
    u0 = np.asarray(operating_command(d.rig, amplifier), float)
    y0 = d.model.y_op.copy()

    def run(name):
        est = BeamEstimator(name, d, amplifier, y0)
        rng = np.random.default_rng(2)
        rows = []
        for k in range(60):
            y = y0 + np.concatenate([[2e-4 * np.sin(0.2 * k)], 0.3 * np.ones(y0.size - 1)]) * (k > 0)
            e = est.step(y + 1e-5 * rng.standard_normal(y0.size), u0 * (1.0 + 0.2 * np.sin(0.1 * k)))
            rows.append(np.concatenate([e.state, e.covariance.ravel(), e.innovation, [e.nis]]))
        return np.array(rows)
    for name in ("ekf_saturation", "ekf_classical"):
        fast = run(name)
        with monkeypatch.context() as m:
            m.setattr(compiled.kernel, "compiled", lambda self: self.py_func)
            slow = run(name)
        np.testing.assert_array_equal(fast, slow)
        assert np.all(np.isfinite(fast)) and not np.array_equal(fast[0], fast[-1])
