"""Offline closed loop of bearing axes: the one place where plant, sensors and controller meet.
Per sample k of each axis: read the sensors, compute the converter command of sample k, hold it
(through the converter's dead time) while the plant integrates to k+1 with the disturbance force
of sample k. The axes are decoupled (reduced masses, paper 002 §II), so each runs on its own;
a coupled rigid-rotor model would replace this loop's per-axis plants by one plant of all axes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotor import axis_plant
from .scenario import BearingScenario, ScenarioAxis
from .setups import ControllerSetup, make_axis_controller


@dataclass
class AxisRun:
    """Everything one axis produced, one row per sample."""
    key: str
    controller: str
    time: np.ndarray
    true_state: np.ndarray      # plant.STATE_NAMES
    flux_density: np.ndarray    # true Hall-pair reading [T]
    voltage: np.ndarray         # mean applied coil voltage over the previous sample [V]
    measurement: np.ndarray     # (position, current, flux density) as the controller saw them
    command: np.ndarray         # converter command u* [V]
    reference: np.ndarray       # position command [m]
    disturbance: np.ndarray     # disturbance force [N]
    failure: str = ""


def run_axis(scenario: BearingScenario, index: int, setup: ControllerSetup | None = None, on_sample=None) -> AxisRun:
    """One axis of the scenario with its configured controller, or with `setup` instead.
    `on_sample(k, plant, reading, command)` sees every sample, for recording."""
    entry: ScenarioAxis = scenario.axes[index]
    setup = setup or entry.controller
    dt, n = scenario.sample_time, scenario.steps + 1
    plant, sensors = axis_plant(scenario, index)
    controller = make_axis_controller(setup, entry.axis.design_model(), dt)
    test = scenario.test
    rec = {k: np.full((n, w), np.nan) for k, w in (("x", 3), ("b", 1), ("v", 1), ("y", 3), ("u", 1), ("r", 1), ("f", 1))}
    failure, last = "", n
    for k in range(n):
        t = k * dt
        s = plant.sample()
        reading = sensors.read(s)
        r, f = test.reference_at(t), test.disturbance_at(t)
        u = controller.update(reading.position, reading.current, reading.flux_density, r)
        if not np.isfinite(u):
            failure, last = f"command not finite at t = {t * 1e3:.3f} ms", k
            break
        rec["x"][k], rec["b"][k], rec["v"][k] = plant.state, s.flux_density, s.voltage
        rec["y"][k] = (reading.position, reading.current, reading.flux_density)
        rec["u"][k], rec["r"][k], rec["f"][k] = u, r, f
        if on_sample is not None:
            on_sample(k, plant, reading, u)
        plant.step(u, f)
    keep = slice(0, last)
    return AxisRun(entry.key, setup.name, np.arange(last) * dt, rec["x"][keep], rec["b"][keep, 0], rec["v"][keep, 0],
                   rec["y"][keep], rec["u"][keep, 0], rec["r"][keep, 0], rec["f"][keep, 0], failure)
