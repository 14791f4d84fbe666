"""Linear algebra of the filters' 1x1 to 4x4 matrices, written out for the compiled kernels
(amb_core.compiled).

In a kernel, np.dot on 2-D operands calls BLAS through scipy (dgemm, dgemv), whose dispatch
and buffer handling are made for large matrices; LAPACK's Cholesky routines cannot be called
from a kernel at all. For matrices this small a loop is a few dozen multiply-adds that stay
inside the kernel's own code. Back to back the loops cost what np.dot did (bench/
beam_step_cost.py printed the beam EKF's prediction at 17-23 us and its correction at 8-12 us
either way); their sums run in index order, so the results do not depend on a BLAS build.
"""
from __future__ import annotations

import math

import numpy as np

from .compiled import jitable


@jitable
def product(a, b):
    """The matrix product a b of two 2-D arrays."""
    n, m = a.shape
    p = b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for j in range(p):
            s = 0.0
            for k in range(m):
                s += a[i, k] * b[k, j]
            out[i, j] = s
    return out


@jitable
def product_with_vector(a, v):
    """a v of a 2-D array a and a 1-D array v."""
    n, m = a.shape
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for k in range(m):
            s += a[i, k] * v[k]
        out[i] = s
    return out


@jitable
def inner(u, v):
    """u . v of two 1-D arrays."""
    s = 0.0
    for i in range(u.shape[0]):
        s += u[i] * v[i]
    return s


@jitable
def congruence(a, b):
    """a b a^T."""
    return product(product(a, b), a.T)


@jitable
def cholesky_factor(S):
    """(L, info): the lower triangular L with S = L L^T, and as LAPACK's dpotrf reports it, 0,
    or the (1-based) row whose pivot is not positive (S is not positive definite; nan included)."""
    n = S.shape[0]
    L = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = S[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i > j:
                L[i, j] = s / L[j, j]
            elif s > 0.0:
                L[i, i] = math.sqrt(s)
            else:
                return L, i + 1
    return L, 0


@jitable
def cholesky_solve(factor, b):
    """S^-1 b from the lower triangular factor L of S = L L^T: forward, then back substitution."""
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
