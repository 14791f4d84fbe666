"""Discrete Kalman filters, paper 000 eqs. (16)-(21).

`ExtendedKalmanFilter` is model-agnostic: it takes a discrete process `propagate(x, u) ->
(x_next, F)` and a measurement `observe(x) -> (y_hat, C)`, both with their Jacobians.
Numerics: the gain and the NIS come from one Cholesky factorisation of S and solves with it
(never an explicit S^-1); the factorisation rejects an S that is not positive definite. The
covariance update uses the Joseph form, which keeps P symmetric positive definite in floating
point (eq. (21)'s (I - K C) P does not).

Speed: the correction lies on the node graph's critical path, so the EKF does the part of it
that does not need the measurement (gain, P[k|k]) in `predict`, which the node runs while the
plant integrates. The matrices are 1x1 to 4x4, so every numpy call costs its fixed overhead,
not its arithmetic. Hence LAPACK's dposv (factorise and solve in one call) through scipy's thin
wrapper instead of np.linalg.cholesky + np.linalg.solve, whose Python-level checks and
error-state handling cost 4-6 and 6-7 us per call against 1.4-2 us for dposv on this machine
(3x3 S); scipy's cho_factor/cho_solve wrap the same routines behind argument checks of 5-9 and
7-13 us. And ndarray.dot rather than the @ operator: on 4x4 operands dot took 0.4-1.1 us
against 0.85-2 us for matmul (numpy 2.4; bench/beam_step_cost.py times the filter). What is
left for the measurement, the correction itself, is one compiled kernel (amb_core.compiled):
the beam EKFs' whole correction with their map to current coordinates (another kernel,
beam.estimation) took 21-24 us as numpy calls and 14-16 us as kernels (beam_step_cost.py,
current4 and voltage).

`SteadyStateKalmanFilter` is the linear filter with a constant gain (the steady-state
linearised estimator of paper 000 §4), in deviations from an operating point.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg.lapack import dposv

from ..compiled import jitable, kernel


class Estimate(NamedTuple):
    """Immutable record of one correction. A NamedTuple, not a frozen dataclass: the beam EKFs
    build two per sample on the critical path, and a frozen dataclass's __init__ (one
    object.__setattr__ per field) took 0.7-1.3 us against 0.35 us (measured)."""
    state: np.ndarray                 # estimate x[k|k]
    covariance: np.ndarray | None     # P[k|k] (None for a constant-gain filter)
    innovation: np.ndarray            # y[k] - y_hat[k|k-1]
    nis: float                        # e^T S^-1 e (0 without S)


class _PredictCorrect:
    """One sample of a filter in two halves, `predict(u_prev)` and `correct(y)`; a node may run
    them at different times, `step` runs them back to back."""
    _first = True

    def step(self, y, u_prev) -> Estimate:
        """Predict with the command of the previous sample (eqs. (17)-(18)), then correct with
        the measurement of this sample (eqs. (19)-(21)). The first call only corrects."""
        if not self._first:
            self.predict(u_prev)
        return self.correct(y)         # clears _first


@jitable
def cholesky_solve(factor, b):
    """S^-1 b from the lower triangle L of S = L L^T (dposv's factor; its upper triangle is not
    part of L): forward, then back substitution. Written out, not LAPACK's dpotrs: a compiled
    kernel cannot call scipy's wrapper, and for the 1 to 3 rows of S the loops are a handful of
    operations."""
    n = b.shape[0]
    z = np.empty(n)
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= factor[i, j] * z[j]
        z[i] = s / factor[i, i]
    w = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = z[i]
        for j in range(i + 1, n):
            s -= factor[j, i] * w[j]
        w[i] = s / factor[i, i]
    return w


@kernel
def kalman_correction(x, y, y_hat, K, factor):
    """(x[k|k], innovation e, NIS e^T S^-1 e) of eq. (19) from the prediction x[k|k-1], the
    measurement y, its prediction y_hat, the gain K of eq. (20) and the Cholesky factor of S."""
    e = y - y_hat
    return x + np.dot(K, e), e, np.dot(e, cholesky_solve(factor, e))


class ExtendedKalmanFilter(_PredictCorrect):
    """The correction's gain K and posterior covariance P[k|k] depend on x[k|k-1] and P[k|k-1]
    only, not on the measurement: `predict` computes them right away (`_measurement_update`), so
    that a node, which predicts while the plant integrates, is left with e, x[k|k] and the NIS
    when the measurement arrives. A correction without a prediction before it (the first one,
    or a second measurement of the same sample) computes them itself. Same arithmetic either
    way."""

    def __init__(self, propagate, observe, Qd: np.ndarray, Rd: np.ndarray, x0, P0):
        self.propagate, self.observe = propagate, observe
        self.Qd, self.Rd = np.asarray(Qd, float), np.asarray(Rd, float)
        self.x = np.array(x0, dtype=float)
        self.P = np.array(P0, dtype=float)
        self._eye = np.eye(self.x.size)
        self._update = None             # _measurement_update() of the current (x, P), once computed
        # load (or compile) the kernel now, not in the first sample, for arrays laid out as
        # _measurement_update makes them (the gain from dposv's solution, its factor as returned)
        self._correction = kalman_correction.compiled()
        m = self.Rd.shape[0]
        factor, KT, _ = dposv(np.eye(m), np.zeros((m, self.x.size)), lower=1)
        self._correction(self.x, np.zeros(m), np.zeros(m), KT.T, factor)

    def predict(self, u_prev) -> None:
        """x[k|k-1], P[k|k-1] from x[k-1|k-1] and the command held over the sample, eqs. (17)-(18),
        and the measurement-independent half of the correction. Split from `correct` so that a
        node can predict as soon as the command is known and only correct once the measurement
        arrives."""
        self._first = False
        x_pred, F = self.propagate(self.x, u_prev)
        self.x = np.asarray(x_pred, dtype=float)
        self.P = F.dot(self.P).dot(F.T) + self.Qd
        self._update = self._measurement_update()

    def _measurement_update(self):
        """(x, P it belongs to, y_hat, K, Cholesky factor of S, P[k|k]): eqs. (19)-(21) without
        the measurement."""
        y_hat, C = self.observe(self.x)
        PCt = self.P.dot(C.T)
        S = C.dot(PCt) + self.Rd
        # one factorisation of S for the check, the gain and (in `correct`) the NIS
        chol, KT, info = dposv(S, PCt.T, lower=1)                 # S^-1 C P
        if info != 0:
            raise np.linalg.LinAlgError(f"innovation covariance S is not positive definite (dposv info {info})")
        K = KT.T                                                  # P C^T S^-1 (S symmetric), eq. (20)
        I_KC = self._eye - K.dot(C)
        P = I_KC.dot(self.P).dot(I_KC.T) + K.dot(self.Rd).dot(K.T)   # Joseph form of eq. (21)
        return self.x, self.P, y_hat, K, chol, 0.5 * (P + P.T)

    def correct(self, y) -> Estimate:
        """x[k|k], P[k|k] from the measurement of sample k, eqs. (19)-(21)."""
        self._first = False
        update = self._update
        if update is None or update[0] is not self.x or update[1] is not self.P:
            update = self._measurement_update()
        self._update = None
        _, _, y_hat, K, chol, P = update
        self.x, e, nis = self._correction(self.x, np.asarray(y, dtype=float), y_hat, K, chol)
        self.P = P
        return Estimate(self.x.copy(), P.copy(), e, nis)


class SteadyStateKalmanFilter(_PredictCorrect):
    """x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1]),  x[k+1|k] = Ad x[k|k] + Bd u[k],
    all in deviations from (x_op, u_op, y_op)."""

    def __init__(self, Ad, Bd, C, M, x_op, u_op, y_op, x0):
        self.Ad, self.Bd, self.C, self.M = (np.asarray(a, float) for a in (Ad, Bd, C, M))
        self.x_op, self.u_op, self.y_op = (np.asarray(a, float) for a in (x_op, u_op, y_op))
        self.dx = np.asarray(x0, float) - self.x_op

    def predict(self, u_prev) -> None:
        self._first = False
        self.dx = self.Ad @ self.dx + self.Bd @ (np.asarray(u_prev, float) - self.u_op)

    def correct(self, y) -> Estimate:
        self._first = False
        e = (np.asarray(y, float) - self.y_op) - self.C @ self.dx
        self.dx = self.dx + self.M @ e
        return Estimate(self.dx + self.x_op, None, e, 0.0)
