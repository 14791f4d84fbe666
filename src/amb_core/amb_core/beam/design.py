"""LQ regulator + steady-state estimator designs of the beam (paper 000 §3-§4, Appendix B),
and their closed-loop check on the full linearised plant (amplifier dynamics included).

A design is made on the model of its configuration (Appendix B). Whether it also stabilises
the plant it will run on is a separate question: configuration (a) ignores the current loop,
so its loop is checked again with the 2000 rad/s current loop and the motion voltage in.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import design as lin
from ..amplifier import AmplifierMode
from ..config import load_yaml
from .linear import (CONFIGURATIONS, LinearModel, amplifier_of, design_model, flux_state_linearization,
                     flux_to_current_coordinates)
from .rig import BeamRig


@dataclass(frozen=True)
class BeamSetup:
    """Weights of one design, as fractions of the rig's maxima (theta_0, thetadot_0, i_max or u_dc)."""
    name: str
    configuration: str
    sample_time: float
    regulator_state_max: tuple[float, ...]
    regulator_input_max: float
    estimator_process_std: tuple[float, ...]
    estimator_measurement_std: tuple[float, ...]
    source: str = ""


STATE_COUNT = {"current2": 2, "current4": 4, "voltage": 4}
OUTPUT_COUNT = {"current2": 1, "current4": 3, "voltage": 3}


def load_setup(path: str | Path, name: str) -> BeamSetup:
    top = load_yaml(path)
    if not top.has(name):
        raise top.error(name, f"unknown setup; this file defines {', '.join(sorted(top.data))}")
    s = top.section(name)
    configuration = s.text("configuration", choices=set(CONFIGURATIONS))
    reg, est = s.section("regulator"), s.section("estimator")
    n, p = STATE_COUNT[configuration], OUTPUT_COUNT[configuration]
    return BeamSetup(
        name=name, configuration=configuration,
        sample_time=s.number("sample_time", positive=True),
        regulator_state_max=tuple(reg.numbers("state_max", length=n, positive=True)),
        regulator_input_max=reg.number("input_max", positive=True),
        estimator_process_std=tuple(est.numbers("process_std", length=n, positive=True)),
        estimator_measurement_std=tuple(est.numbers("measurement_std", length=p, positive=True)),
        source=str(path))


def state_scales(rig: BeamRig, configuration: str) -> np.ndarray:
    base = [rig.touchdown_angle, rig.max_rate]
    return np.array(base if configuration == "current2" else base + [rig.max_current] * 2)


def output_scales(rig: BeamRig, configuration: str) -> np.ndarray:
    return np.array([rig.touchdown_angle] + ([] if configuration == "current2" else [rig.max_current] * 2))


def input_scale(rig: BeamRig, configuration: str) -> float:
    return rig.dc_link_voltage if configuration == "voltage" else rig.max_current


@dataclass(frozen=True)
class ClosedLoopCheck:
    name: str
    eigenvalues: np.ndarray   # continuous or continuous-equivalent [1/s]
    with_estimator: bool = True   # the loop as it runs (False: true-state feedback, for comparison)

    @property
    def max_real(self) -> float:
        return float(np.max(self.eigenvalues.real))

    @property
    def stable(self) -> bool:
        return self.max_real < 0.0


@dataclass(frozen=True)
class BeamDesign:
    rig: BeamRig
    setup: BeamSetup
    model: LinearModel
    Qr: np.ndarray
    Rr: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    K: np.ndarray                   # u = -K x
    L: np.ndarray                   # continuous estimator gain
    regulator_poles: np.ndarray
    estimator_poles: np.ndarray
    Ad: np.ndarray                  # ZOH model at the sample time
    Bd: np.ndarray
    M: np.ndarray                   # discrete filter-form estimator gain
    P_prior: np.ndarray             # its steady-state prior covariance (design coordinates)
    checks: list[ClosedLoopCheck] = field(default_factory=list)

    @property
    def sample_time(self) -> float:
        return self.setup.sample_time


def estimator_noise(rig: BeamRig, configuration: str, process_std, measurement_std) -> tuple[np.ndarray, np.ndarray]:
    """Noise intensities (Q, R) of the estimator design, eq. (24): diagonal, each standard
    deviation given as a multiple of its state's or output's scale (theta_0, theta_dot_0, i_max)."""
    Q = np.diag((np.array(process_std) * state_scales(rig, configuration)) ** 2)
    R = np.diag(measurement_std_si(rig, configuration, measurement_std) ** 2)
    return Q, R


def measurement_std_si(rig: BeamRig, configuration: str, measurement_std) -> np.ndarray:
    """Measurement noise standard deviations of eq. (24) in SI units (rad, A)."""
    return np.array(measurement_std) * output_scales(rig, configuration)


def design_beam(rig: BeamRig, setup: BeamSetup) -> BeamDesign:
    c = setup.configuration
    model = design_model(rig, c, rig.circuit(saturating=False))
    Qr = lin.bryson(np.array(setup.regulator_state_max) * state_scales(rig, c))
    Rr = lin.bryson([setup.regulator_input_max * input_scale(rig, c)] * 2)
    Q, R = estimator_noise(rig, c, setup.estimator_process_std, setup.estimator_measurement_std)
    K, reg_poles = lin.lq_regulator(model.A, model.B, Qr, Rr)
    L, est_poles = lin.kalman_estimator(model.A, model.C, Q, R)
    Ad, Bd = lin.zoh(model.A, model.B, setup.sample_time)
    M, P_prior = lin.discrete_kalman_gain(Ad, model.C, Q, R, setup.sample_time)
    d = BeamDesign(rig, setup, model, Qr, Rr, Q, R, K, L, lin.sorted_eigenvalues(reg_poles),
                   lin.sorted_eigenvalues(est_poles), Ad, Bd, M, P_prior)
    d.checks.extend(closed_loop_checks(d))
    return d


def full_plant(rig: BeamRig, configuration: str, saturating: bool, amplifier: AmplifierMode | None = None):
    """Linearised plant the design runs on, in its own coordinates: (A, B, C_meas, state_map),
    C_meas gives the design's measurements, state_map the design state, from the plant state."""
    amplifier = amplifier or amplifier_of(configuration)
    circuit = rig.circuit(saturating)
    if amplifier is AmplifierMode.IDEAL_CURRENT:
        m = design_model(rig, "current2", circuit)
        if configuration != "current2":
            raise ValueError("an ideal current source only fits configuration current2")
        return m.A, m.B, m.C, np.eye(2)
    model, A, B, x_op, _ = flux_state_linearization(rig, circuit, amplifier)
    T = flux_to_current_coordinates(model, x_op)
    if configuration == "current2":
        return A, B, T[:1, :], T[:2, :]
    return A, B, T[[0, 2, 3], :], T


def closed_loop_checks(d: BeamDesign) -> list[ClosedLoopCheck]:
    c, m = d.setup.configuration, d.model
    checks = []
    ideal_iron = full_plant(d.rig, c, False)
    for saturating, label in ((False, "ideal iron"), (True, "saturating iron at bias")):
        Ap, Bp, Cp, S = full_plant(d.rig, c, True) if saturating else ideal_iron
        amp = amplifier_of(c).value
        if not saturating:
            checks.append(ClosedLoopCheck(f"full plant ({label}, {amp} amplifier), state feedback",
                                          lin.sorted_eigenvalues(np.linalg.eigvals(Ap - Bp @ d.K @ S)),
                                          with_estimator=False))
        loop = lin.output_feedback_loop(Ap, Bp, Cp, m.A, m.B, m.C, d.K, d.L)
        checks.append(ClosedLoopCheck(f"full plant ({label}, {amp} amplifier), with estimator",
                                      lin.sorted_eigenvalues(np.linalg.eigvals(loop))))
    Ap, Bp, Cp, _ = ideal_iron
    Apd, Bpd = lin.zoh(Ap, Bp, d.sample_time)
    z = np.linalg.eigvals(lin.sampled_output_feedback_loop(Apd, Bpd, Cp, d.Ad, d.Bd, m.C, d.K, d.M))
    checks.append(ClosedLoopCheck(f"full plant (ideal iron) sampled at Ts = {d.sample_time * 1e6:g} us, "
                                  "discrete estimator", lin.sorted_eigenvalues(lin.continuous_equivalent(z, d.sample_time))))
    return checks


def ideal_source_check(d: BeamDesign) -> ClosedLoopCheck:
    """Configuration (a) on an ideal current source: the plant the paper's (a) results imply."""
    Ap, Bp, Cp, _ = full_plant(d.rig, "current2", False, AmplifierMode.IDEAL_CURRENT)
    loop = lin.output_feedback_loop(Ap, Bp, Cp, d.model.A, d.model.B, d.model.C, d.K, d.L)
    return ClosedLoopCheck("ideal current source, with estimator", lin.sorted_eigenvalues(np.linalg.eigvals(loop)))
