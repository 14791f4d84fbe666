"""Fixed-step integration shared by the plants."""
from __future__ import annotations

from .compiled import jitable


@jitable
def rk4(f, x, u, h, k1):
    """One classical RK4 step of dx/dt = f(x, u); k1 = f(x, u) is given by the caller
    (plants reuse it for what they record). x is a list (or tuple) of floats, f returns a list;
    a compiled kernel can call it with a jitable f (amb_core.compiled).
    (0.5 * h) and (h / 6.0) are formed once: the products are evaluated left to right anyway,
    so the result is the same to the bit."""
    hh = 0.5 * h
    x2 = [a + hh * b for a, b in zip(x, k1)]
    k2 = f(x2, u)
    x3 = [a + hh * b for a, b in zip(x, k2)]
    k3 = f(x3, u)
    x4 = [a + h * b for a, b in zip(x, k3)]
    k4 = f(x4, u)
    h6 = h / 6.0
    return [a + h6 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
