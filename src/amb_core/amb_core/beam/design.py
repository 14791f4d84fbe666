"""LQ regulator + steady-state estimator designs of the beam (paper 000 §3-§4, Appendix B),
and their closed-loop check on the full linearised plant (amplifier dynamics included).

A design is made on the model of its configuration (Appendix B). Whether it also stabilises
the plant it will run on is a separate question: configuration (a) ignores the current loop,
so its loop is checked again with the 2000 rad/s current loop and the motion voltage in.

Flux control (`flux`, §2.1.3, beam.flux_control) has two models: its position loop is an LQ
design on the rigid body (eq. (8)); its estimators see the voltage-amplifier plant in flux
coordinates, linearised at the bias flux of the saturating circuit (the flux the scheme holds,
so the steady-state filter's operating point is the plant's). The estimator noise is given in
the sensors' coordinates (theta, theta_dot, i1, i2) as for (c) and mapped into flux coordinates
with eq. (13) linearised there (the map the EKFs of (b) and (c) apply to their flux states): the
EKF of `flux` is the EKF of `voltage`, reporting its flux states instead of currents.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import design as lin
from ..amplifier import AmplifierMode
from ..config import ConfigError, load_yaml
from .flux_control import FluxControlDesign, FluxStateFeedback, bias_force, design_flux_control
from .flux_observer import flux_observer_of
from .linear import (CONFIGURATIONS, LinearModel, amplifier_of, design_model, flux_state_linearization,
                     flux_to_current_coordinates, flux_to_current_transform)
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
    flux_observer_pole: float | None = None    # flux only: linearised pole of eq. (15) at bias [1/s]


STATE_COUNT = {"current2": 2, "current4": 4, "voltage": 4, "flux": 4}    # estimator noise states
REGULATOR_STATE_COUNT = {**STATE_COUNT, "flux": 2}                    # flux: the outer loop's (theta, theta_dot)
OUTPUT_COUNT = {"current2": 1, "current4": 3, "voltage": 3, "flux": 3}


def load_setup(path: str | Path, name: str) -> BeamSetup:
    top = load_yaml(path)
    if not top.has(name):
        raise top.error(name, f"unknown setup; this file defines {', '.join(sorted(top.data))}")
    s = top.section(name)
    configuration = s.text("configuration", choices=set(CONFIGURATIONS))
    reg, est = s.section("regulator"), s.section("estimator")
    n, p = STATE_COUNT[configuration], OUTPUT_COUNT[configuration]
    pole = None
    if configuration == "flux":
        obs = s.section("flux_observer")
        pole = obs.number("pole")
        if pole >= 0.0:
            raise obs.error("pole", f"must be negative (a stable observer), got {pole:g}")
    elif s.has("flux_observer"):
        raise s.error("flux_observer", f"only a setup of configuration flux has a flux observer, this one is {configuration}")
    return BeamSetup(
        name=name, configuration=configuration,
        sample_time=s.number("sample_time", positive=True),
        regulator_state_max=tuple(reg.numbers("state_max", length=REGULATOR_STATE_COUNT[configuration], positive=True)),
        regulator_input_max=reg.number("input_max", positive=True),
        estimator_process_std=tuple(est.numbers("process_std", length=n, positive=True)),
        estimator_measurement_std=tuple(est.numbers("measurement_std", length=p, positive=True)),
        source=str(path), flux_observer_pole=pole)


def state_scales(rig: BeamRig, configuration: str) -> np.ndarray:
    """Scales of the estimator noise states (flux: the sensors' coordinates, as for voltage)."""
    base = [rig.touchdown_angle, rig.max_rate]
    return np.array(base if configuration == "current2" else base + [rig.max_current] * 2)


def regulator_state_scales(rig: BeamRig, configuration: str) -> np.ndarray:
    """Bryson scales of the regulator states: flux control's outer loop has (theta, theta_dot) only."""
    return state_scales(rig, configuration)[:REGULATOR_STATE_COUNT[configuration]]


def output_scales(rig: BeamRig, configuration: str) -> np.ndarray:
    return np.array([rig.touchdown_angle] + ([] if configuration == "current2" else [rig.max_current] * 2))


def input_scale(rig: BeamRig, configuration: str) -> float:
    """i_max, u_dc (voltage, §4.2), or for flux the force scale 2 f0 (beam.flux_control)."""
    if configuration == "flux":
        return 2.0 * bias_force(rig)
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
    flux: FluxControlDesign | None = None   # flux control: outer loop, flux loops, flux observer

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
    if c == "flux":
        return design_flux_beam(rig, setup)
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


def design_flux_beam(rig: BeamRig, setup: BeamSetup) -> BeamDesign:
    """Flux control (module docstring): K and regulator poles are the outer loop's (f_r = -K x on
    (theta, theta_dot)); model, Q, L, M, P_prior the estimator design in flux coordinates."""
    c, dt = setup.configuration, setup.sample_time
    model = design_model(rig, c, rig.circuit(saturating=True))
    Q_sensors, R = estimator_noise(rig, c, setup.estimator_process_std, setup.estimator_measurement_std)
    T_inv = np.linalg.inv(flux_to_current_transform(model.C))    # model.C: dy/dx of eq. (13) at the bias flux
    Q = T_inv @ Q_sensors @ T_inv.T
    L, est_poles = lin.kalman_estimator(model.A, model.C, Q, R)
    Ad, Bd = lin.zoh(model.A, model.B, dt)
    M, P_prior = lin.discrete_kalman_gain(Ad, model.C, Q, R, dt)
    Qr = lin.bryson(np.array(setup.regulator_state_max) * regulator_state_scales(rig, c))
    Rr = lin.bryson([setup.regulator_input_max * input_scale(rig, c)])
    try:
        flux = design_flux_control(rig, Qr, Rr, Q_sensors[:2, :2], R[:1, :1], setup.flux_observer_pole, dt)
    except ValueError as exc:     # an observer pole the rig's coil cannot have
        raise ConfigError(setup.source, f"{setup.name}.flux_observer.pole", str(exc)) from None
    d = BeamDesign(rig, setup, model, Qr, Rr, Q, R, flux.K, L, flux.outer_poles, lin.sorted_eigenvalues(est_poles),
                   Ad, Bd, M, P_prior, flux=flux)
    d.checks.extend(flux_closed_loop_checks(d))
    return d


# central-difference steps of the flux scheme's linearisation: theta, theta_dot, Phi1, Phi2 / u / (theta, i1, i2)
_STATE_STEPS = np.array([1e-7, 1e-4, 1e-10, 1e-10])
_INPUT_STEPS = np.array([1e-4, 1e-4])
_OUTPUT_STEPS = np.array([1e-7, 1e-6, 1e-6])


def flux_feedback_gain(d: BeamDesign) -> np.ndarray:
    """K_eq with du = -K_eq dx_hat: the flux controller (outer LQ, eq. (14), flux loops) linearised
    at the operating point by central differences of the code that runs."""
    controller = FluxStateFeedback(d.rig, d.flux)
    return -lin.central_differences(controller.command, d.model.x_op, _STATE_STEPS)


def flux_observer_step_matrices(d: BeamDesign) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, Q_u, W) of the flux observer's sample, linearised at the operating point by central
    differences of the code that runs: dx[k] = P dx[k-1] + Q_u du[k-1] + W dy[k]."""
    m = d.model
    obs = flux_observer_of(d, 0.0)

    def step(x_prev, u, y):
        obs.reset(x_prev)
        obs.predict(u)
        return obs.correct(y).state
    x, u, y = m.x_op, m.u_op, m.y_op
    return (lin.central_differences(lambda v: step(v, u, y), x, _STATE_STEPS),
            lin.central_differences(lambda v: step(x, v, y), u, _INPUT_STEPS),
            lin.central_differences(lambda v: step(x, u, v), y, _OUTPUT_STEPS))


def flux_closed_loop_checks(d: BeamDesign) -> list[ClosedLoopCheck]:
    """The flux scheme linearised on the plant it runs on. Its design model is that plant (the
    voltage amplifier and saturating iron linearised at the bias flux). An ideal-iron plant would
    come to rest elsewhere (the feed-forward's and the observer's eq. (13) are the saturating
    one), so the loop is not linearised on it."""
    m, K = d.model, flux_feedback_gain(d)
    plant = "full plant (saturating iron at bias, voltage amplifier)"
    checks = [ClosedLoopCheck(f"{plant}, flux loops + LQ, state feedback",
                              lin.sorted_eigenvalues(np.linalg.eigvals(m.A - m.B @ K)), with_estimator=False),
              ClosedLoopCheck(f"{plant}, with the steady-state estimator",
                              lin.sorted_eigenvalues(np.linalg.eigvals(lin.output_feedback_loop(m.A, m.B, m.C, m.A, m.B, m.C,
                                                                                                 K, d.L))))]
    ts = f"sampled at Ts = {d.sample_time * 1e6:g} us"
    z = np.linalg.eigvals(lin.sampled_output_feedback_loop(d.Ad, d.Bd, m.C, d.Ad, d.Bd, m.C, K, d.M))
    checks.append(ClosedLoopCheck(f"{plant} {ts}, discrete steady-state estimator",
                                  lin.sorted_eigenvalues(lin.continuous_equivalent(z, d.sample_time))))
    P, Qu, W = flux_observer_step_matrices(d)
    z = np.linalg.eigvals(lin.sampled_estimator_loop(d.Ad, d.Bd, m.C, P, Qu, W, K))
    checks.append(ClosedLoopCheck(f"{plant} {ts}, flux observer",
                                  lin.sorted_eigenvalues(lin.continuous_equivalent(z, d.sample_time))))
    return checks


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
