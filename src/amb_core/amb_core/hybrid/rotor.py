"""All axes of a bearing scenario as one simulated rotor: the plant the graph's plant_sim node
runs. The axes are decoupled (each with its reduced mass, paper 002 §II), so the rotor is one
AxisPlant and one AxisSensors per axis, stepped together; this is the seam where a coupled
rigid-rotor model would replace the per-axis plants.

Axis i uses exactly the plant and the noise sequence of `closed_loop.run_axis(scenario, i)`, so
a lockstep graph run equals the offline run of every axis.
"""
from __future__ import annotations

from .plant import STATE_NAMES, AxisPlant, AxisSample
from .scenario import BearingScenario
from .sensors import AxisSensors


def axis_plant(scenario: BearingScenario, index: int) -> tuple[AxisPlant, AxisSensors]:
    """The plant and the sensors of axis `index`, as every loop of the scenario builds them."""
    plant = AxisPlant(scenario.axes[index].axis, scenario.sample_time, scenario.plant_substeps)
    return plant, AxisSensors(scenario.noise, scenario.axis_seed(index))


class DecoupledRotor:
    def __init__(self, scenario: BearingScenario):
        self.scenario = scenario
        parts = [axis_plant(scenario, i) for i in range(len(scenario.axes))]
        self.plants = [p for p, _ in parts]
        self.sensors = [s for _, s in parts]
        self.samples = 0

    @property
    def state_names(self) -> list[str]:
        """'<axis>/<state>' for every axis, in the order of true_state()."""
        return [f"{a.key}/{name}" for a in self.scenario.axes for name in STATE_NAMES]

    def readings(self) -> list[AxisSample]:
        """What the sensors report now, one per axis (draws each axis's noise of this sample)."""
        return [s.read(p.sample()) for p, s in zip(self.plants, self.sensors)]

    def true_state(self) -> list[float]:
        return [v for p in self.plants for v in p.true_state()]

    def step(self, commands) -> None:
        """Hold the converter commands u* [V] (one per axis) over one sample, with the scenario's
        disturbance force of this sample."""
        force = self.scenario.test.disturbance_at(self.samples * self.scenario.sample_time)
        for plant, u in zip(self.plants, commands):
            plant.step(u, force)
        self.samples += 1
