"""Nonlinear balancing-beam plant: the model of `models.py` integrated over one sample with a
zero-order-hold command, touchdown stops at +-theta_0, and the sensor readings of a sample.

The true state is always x = (theta, theta_dot, Phi1, Phi2). With an ideal current source the
fluxes follow the commanded currents instantly (eq. (3)) and only (theta, theta_dot) integrate.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..amplifier import AmplifierMode
from ..integration import rk4
from .models import FLUX_STATE_NAMES, AngleStateModel, FluxStateModel, pole_fluxes
from .rig import BeamRig


# the plant's ground truth as recorded: its state, then the true coil currents
TRUE_STATE_NAMES = (*FLUX_STATE_NAMES, "current_1[A]", "current_2[A]")


@dataclass(frozen=True)
class BeamSample:
    """What the sensors and amplifiers of the rig report at one sample instant."""
    theta: float                        # [rad]
    currents: tuple[float, float]       # [A]
    flux_densities: tuple[float, float]  # [T]
    voltages: tuple[float, float]       # mean coil voltage over the previous sample [V]


class BeamPlant:
    state_names = FLUX_STATE_NAMES

    def __init__(self, rig: BeamRig, amplifier: AmplifierMode, sample_time: float, substeps: int):
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        self.rig, self.amplifier = rig, amplifier
        self.sample_time, self.substeps = sample_time, substeps
        self.circuit = rig.circuit(saturating=True)
        if amplifier is AmplifierMode.IDEAL_CURRENT:
            self._angle_model = AngleStateModel(rig, self.circuit)
            self._flux_model = None
        else:
            self._flux_model = FluxStateModel(rig, self.circuit, amplifier)
        self.state = [0.0, 0.0, 0.0, 0.0]
        self._voltages = (0.0, 0.0)
        self._currents = (0.0, 0.0)
        # read once: _stop runs after every RK4 substep; without the lookups through the rig
        # and the max() calls it takes 0.13 us instead of 0.39 us (measured)
        self._unipolar, self._limit = rig.unipolar, rig.touchdown_angle
        self._restitution, self._pole_area = rig.touchdown_restitution, rig.magnet.pole_area

    def reset(self, theta: float, theta_dot: float = 0.0) -> None:
        """At angle theta with both coils carrying the bias current i0 (the amplifiers already on)."""
        i0 = self.rig.bias_current
        self.state = [theta, theta_dot, *pole_fluxes(self.rig, self.circuit, theta, (i0, i0))]
        self._currents = (i0, i0)
        r = self.rig.coil_resistance
        self._voltages = (r * i0, r * i0)

    def _stop(self, x: list[float]) -> list[float]:
        """Touchdown stops at +-theta_0: clamp the angle and reverse (restitution) the velocity.
        Unipolar converters: a coil current (so its flux) that reaches zero stays there."""
        if self._unipolar and len(x) == 4:
            if x[2] < 0.0:             # max(x, 0.0) without the call; -0.0 and nan stay as they are
                x[2] = 0.0
            if x[3] < 0.0:
                x[3] = 0.0
        limit = self._limit
        if x[0] > limit:
            x[0] = limit
            if x[1] > 0.0:
                x[1] = -self._restitution * x[1]
        elif x[0] < -limit:
            x[0] = -limit
            if x[1] < 0.0:
                x[1] = -self._restitution * x[1]
        return x

    def step(self, command) -> None:
        """Apply `command` (current references [A] or voltages [V]) for one sample time."""
        u = (float(command[0]), float(command[1]))
        h = self.sample_time / self.substeps
        x = self.state
        if self._flux_model is None:
            self._step_ideal_source(u, h)
            return
        model = self._flux_model
        held = model.held_input(u)
        f, stop = model.derivative_held, self._stop
        v1_sum = v2_sum = 0.0
        for _ in range(self.substeps):
            k1, _, (v1, v2) = model.derivative_with_coils(x, held)
            v1_sum += v1
            v2_sum += v2
            x = stop(rk4(f, x, held, h, k1))
        self.state = x
        self._voltages = (v1_sum / self.substeps, v2_sum / self.substeps)
        self._currents = model.currents(x)

    def _step_ideal_source(self, u, h) -> None:
        model = self._angle_model
        phi_start = self.state[2:]
        x = self.state[:2]
        currents = model.realised_currents(u)
        f, stop = model.derivative_held, self._stop
        for _ in range(self.substeps):
            x = stop(rk4(f, x, currents, h, f(x, currents)))
        phi1, phi2 = model.fluxes(x[0], u)
        n, r = self.rig.magnet.turns, self.rig.coil_resistance
        i1, i2 = currents
        self._voltages = (n * (phi1 - phi_start[0]) / self.sample_time + r * i1,
                          n * (phi2 - phi_start[1]) / self.sample_time + r * i2)
        self._currents = (i1, i2)
        self.state = [x[0], x[1], phi1, phi2]

    def true_state(self) -> list[float]:
        """Ground truth in the order of TRUE_STATE_NAMES."""
        return [*self.state, *self._currents]

    def sample(self) -> BeamSample:
        s = self._pole_area
        return BeamSample(self.state[0], self._currents, (self.state[2] / s, self.state[3] / s), self._voltages)
