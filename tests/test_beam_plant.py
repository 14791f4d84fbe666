"""The beam plant's compiled sample (amb_core.compiled): the same arithmetic as the Python code
it is compiled from, over every branch it has (touchdown, voltage limit, unipolar coils)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from amb_core.amplifier import AmplifierMode
from amb_core.beam.plant import BeamPlant, touchdown_stop
from amb_core.beam.rig import load_beam_rig
from helpers import RIG

RIG_DATA = load_beam_rig(RIG)
TS = 1e-4


def commands(amplifier: AmplifierMode, n: int, hold: int = 10, seed: int = 3) -> np.ndarray:
    """Random commands, each held for `hold` samples, that reach past the amplifier's limits:
    voltages beyond +-u_dc, current references below zero (unipolar coils) and above i_max."""
    rng = np.random.default_rng(seed)
    scale = RIG_DATA.dc_link_voltage if amplifier is AmplifierMode.VOLTAGE else RIG_DATA.max_current
    low = -1.5 if amplifier is AmplifierMode.VOLTAGE else -0.3
    return np.repeat(rng.uniform(low, 1.5, (n // hold, 2)) * scale, hold, axis=0)


def trajectory(amplifier: AmplifierMode, rig=RIG_DATA, n: int = 400, compiled: bool = True) -> np.ndarray:
    plant = BeamPlant(rig, amplifier, TS, 4)
    if not compiled:        # the kernel's own Python code, run by the interpreter
        plant._sample = plant._sample.py_func
    plant.reset(-0.5 * rig.touchdown_angle)
    rows = []
    for u in commands(amplifier, n):
        plant.step(u)
        s = plant.sample()
        rows.append([*plant.true_state(), *s.flux_densities, *s.voltages])
    return np.array(rows)


@pytest.mark.parametrize("amplifier", list(AmplifierMode))
def test_compiled_sample_equals_its_python_code(amplifier):
    """Bit for bit: numba compiles without fast-math, so IEEE arithmetic in the same order."""
    rig = dataclasses.replace(RIG_DATA, touchdown_restitution=0.4)
    compiled = trajectory(amplifier, rig)
    interpreted = trajectory(amplifier, rig, compiled=False)
    np.testing.assert_array_equal(compiled, interpreted)
    theta = compiled[:, 0]
    assert np.any(np.abs(theta) == rig.touchdown_angle), "the run never reached a stop"
    if amplifier is AmplifierMode.VOLTAGE:   # a current loop clips its reference at 0 A and never crosses it
        assert np.any(compiled[:, 2:4] == 0.0), "no coil flux was driven to zero (unipolar clamp)"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_touchdown_stop_clamps_the_angle_and_reverses_the_speed_by_the_restitution(sign):
    limit, e = 2e-3, 0.4
    x = touchdown_stop([sign * 2.5e-3, sign * 0.3, 1e-4, 2e-4], (True, limit, e))
    assert x == [sign * limit, -sign * e * 0.3, 1e-4, 2e-4]
    # moving away from the stop already: the speed stays as it is
    assert touchdown_stop([sign * 2.5e-3, -sign * 0.3], (False, limit, e)) == [sign * limit, -sign * 0.3]


def test_unipolar_stop_keeps_fluxes_from_reversing():
    assert touchdown_stop([0.0, 0.0, -1e-6, 2e-4], (True, 1.0, 0.0)) == [0.0, 0.0, 0.0, 2e-4]
    assert touchdown_stop([0.0, 0.0, -1e-6, 2e-4], (False, 1.0, 0.0)) == [0.0, 0.0, -1e-6, 2e-4]
