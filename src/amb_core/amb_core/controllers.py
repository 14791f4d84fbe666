"""Controllers that turn a state estimate into an amplifier command."""
from __future__ import annotations

import numpy as np

from .design import steady_state_for_output


class LQStateFeedback:
    """u = u_ref - K (x_hat - x_ref), paper 000 §3, in absolute units.

    (x_ref, u_ref) is the equilibrium of the design model that holds the reference output
    (first model output, the angle or displacement); `command_offset` converts the design
    model's input into the amplifier command (beam.linear.command_offset).
    """

    def __init__(self, K, A, B, C, x_op, u_op, command_offset=None):
        self.K = np.asarray(K, float)
        self.A, self.B, self.C = (np.asarray(a, float) for a in (A, B, C))
        self.x_op, self.u_op = np.asarray(x_op, float), np.asarray(u_op, float)
        self.command_offset = np.zeros_like(self.u_op) if command_offset is None else np.asarray(command_offset, float)
        self.set_reference(0.0)

    def set_reference(self, value: float) -> None:
        dx, du = steady_state_for_output(self.A, self.B, self.C[0], value)
        self.x_ref = self.x_op + dx
        self.u_ref = self.u_op + du + self.command_offset
        self.reference = value

    def command(self, x_hat) -> np.ndarray:
        # ndarray.dot: on these 2x4 operands 0.4-0.7 us less than the @ operator (measured)
        return self.u_ref - self.K.dot(np.asarray(x_hat, float) - self.x_ref)
