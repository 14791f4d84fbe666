"""The rig's sensors as the estimator sees them: the angle and both coil currents with seeded
Gaussian noise (standard deviations from the estimator design's R, paper 000 eqs. (23)-(24));
Hall-sensor flux densities and applied voltages as the plant reports them.

One `BeamSensors` object draws the noise of every sample in order, so an offline run and a
graph run of the same scenario see the same noise sequence.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import BeamDesign, measurement_std_si
from .plant import BeamSample


@dataclass(frozen=True)
class BeamReading:
    theta: float
    currents: tuple[float, float]
    flux_densities: tuple[float, float]
    voltages: tuple[float, float]

    def measurement(self, outputs: int) -> np.ndarray:
        return measurement_vector(self.theta, self.currents, outputs)


def measurement_vector(theta: float, currents, outputs: int) -> np.ndarray:
    """Estimator measurement vector y = (theta[, i1, i2]): the first `outputs` of them."""
    return np.array([theta, *currents][:outputs])


def sensor_noise_std(design: BeamDesign) -> tuple[float, float]:
    """(angle, current) noise std: the design's R; a design that does not measure the currents
    (current2) leaves them noise-free."""
    std = measurement_std_si(design.rig, design.setup.configuration, design.setup.estimator_measurement_std)
    return float(std[0]), float(std[1]) if std.size > 1 else 0.0


NOISE_BLOCK = 1024     # samples of noise drawn at once


class BeamSensors:
    """The noise of sample k is (angle, current 1, current 2) std times the k-th three standard
    normal draws of the seeded generator. They are drawn NOISE_BLOCK samples at a time: the
    generator fills an array with the same draws in the same order as one call per sample, and
    a draw of three numbers per sample was about half the time of `read`, which runs on the node
    graph's critical path."""

    def __init__(self, angle_std: float, current_std: float, seed: int, enabled: bool = True):
        self.std = np.array([angle_std, current_std, current_std]) if enabled else np.zeros(3)
        self.rng = np.random.default_rng(seed)
        self._noise: list[list[float]] = []
        self._next = 0

    def _noise_of_next_sample(self) -> list[float]:
        if self._next == len(self._noise):
            self._noise = (self.rng.standard_normal((NOISE_BLOCK, 3)) * self.std).tolist()
            self._next = 0
        self._next += 1
        return self._noise[self._next - 1]

    def read(self, sample: BeamSample) -> BeamReading:
        n0, n1, n2 = self._noise_of_next_sample()
        return BeamReading(sample.theta + n0, (sample.currents[0] + n1, sample.currents[1] + n2),
                           sample.flux_densities, sample.voltages)
