"""Offline closed loop: lift-up and reference step on the nonlinear plant."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from amb_core.beam.closed_loop import run_beam
from amb_core.beam.design import design_beam
from amb_core.beam.metrics import beam_metrics
from amb_core.beam.scenario import load_beam_scenario
from helpers import CONFIG

SCENARIOS = CONFIG / "scenarios"


def shortened(name, duration=0.03, step_time=0.015):
    sc = load_beam_scenario(SCENARIOS / f"{name}.yaml")
    steps = tuple(dataclasses.replace(s, time=step_time) for s in sc.reference_steps[:1])
    return dataclasses.replace(sc, duration=duration, reference_steps=steps)


# configurations whose design is linearly stable on the plant they drive (see test_design.py)
STABLE_ON_PLANT = ["beam_current2_ideal_source", "beam_current4", "beam_voltage"]


@pytest.mark.parametrize("name", STABLE_ON_PLANT)
@pytest.mark.parametrize("estimator", ["steady_state", "ekf_saturation"])
def test_liftup_and_step_are_stable(name, estimator):
    # current4 runs at 4 us (5x the steps); voltage has a slow -140 1/s regulator pole
    sc = shortened(name, duration=0.012, step_time=0.006) if name == "beam_current4" else \
        load_beam_scenario(SCENARIOS / f"{name}.yaml")
    run = run_beam(sc, estimator)
    m = beam_metrics(run)
    assert run.failure == ""
    assert m.completed and m.stable
    theta = run.true_state[:, 0]
    # the beam leaves the stop region, crosses zero and never touches down again
    assert theta.min() < 0.0
    lifted = run.time > 0.002
    assert np.all(np.abs(theta[lifted]) < sc.rig.touchdown_angle)
    # at rest near the reference at the end: the LQ loop has no integral action and the iron's
    # saturation lowers k_i and k_x against the design, so a static error remains
    tail = theta[-len(theta) // 10:]
    assert np.ptp(tail) < 0.1 * sc.rig.touchdown_angle
    assert abs(tail.mean() - run.reference[-1]) < 0.15 * sc.rig.touchdown_angle
    # currents within what the amplifiers can drive
    assert run.true_currents.min() >= 0.0 and run.true_currents.max() <= sc.rig.max_current + 1e-9


def test_configuration_a_on_the_current_loop_is_reported_unstable():
    from amb_bringup.sim_report import stability_warnings
    sc = shortened("beam_current2")
    design = design_beam(sc.rig, sc.setup)
    warnings = stability_warnings(design, sc.amplifier)
    assert warnings and "UNSTABLE" in warnings[0]


def test_same_seed_same_run_other_seed_other_noise():
    sc = shortened("beam_voltage", duration=0.004, step_time=0.002)
    a, b = run_beam(sc, "ekf_saturation"), run_beam(sc, "ekf_saturation")
    assert np.array_equal(a.estimate, b.estimate) and np.array_equal(a.true_state, b.true_state)
    c = run_beam(dataclasses.replace(sc, seed=sc.seed + 1), "ekf_saturation")
    assert not np.array_equal(a.measurement, c.measurement)


def test_noise_free_estimators_track_the_true_state_closely():
    sc = dataclasses.replace(shortened("beam_voltage", duration=0.01, step_time=0.005), measurement_noise=False)
    run = run_beam(sc, "ekf_saturation")
    err = np.abs(run.estimate - run.true_design_state)[run.time > 0.002]
    # the saturation EKF runs on the plant's own equations: errors far below the sensor noise level
    assert err[:, 0].max() < 0.01 * sc.rig.touchdown_angle


@pytest.mark.parametrize("estimator", ["flux_observer", "ekf_saturation"])
@pytest.mark.parametrize("name", ["beam_flux", "beam_flux_noise_free"])
def test_flux_control_lifts_off_and_holds_the_reference(name, estimator):
    """Paper 000 §2.1.3 on the nonlinear plant with either estimator: the beam drops onto the stop
    (coil 2 starts at the 29 um gap with the bias current), lifts off, crosses zero, settles and
    follows the step. The force is gap-independent, so no static error remains without noise."""
    sc = load_beam_scenario(SCENARIOS / f"{name}.yaml")
    run = run_beam(sc, estimator)
    m = beam_metrics(run)
    assert run.failure == "" and m.completed and m.stable
    theta, limit = run.true_state[:, 0], sc.rig.touchdown_angle
    assert theta.min() < 0.0 and run.time[np.argmax(theta < 0.0)] < 0.01    # crosses zero within 10 ms
    assert np.all(np.abs(theta[run.time > 0.002]) < limit)                   # off the stop for good
    tail = theta[-len(theta) // 10:]
    assert run.true_currents.min() >= 0.0 and run.true_currents.max() < 0.5 * sc.rig.max_current
    if sc.measurement_noise:      # the flux estimates' current noise moves the beam by a few 10 urad
        assert abs(tail.mean() - run.reference[-1]) < 0.03 * limit and np.ptp(tail) < 0.1 * limit
    else:
        assert m.liftup_settling_ms < 10.0 and m.step_settling_ms < 10.0 and m.step_overshoot_pct < 10.0
        assert abs(m.step_final_error_mrad) < 1e-4 * limit * 1e3


def test_sensor_noise_is_the_seeded_sequence_of_one_draw_per_sample():
    """Noise drawn in blocks: sample k still gets the k-th three standard normal draws of the
    seeded generator times the std, across block boundaries."""
    from amb_core.beam.plant import BeamSample
    from amb_core.beam.sensors import NOISE_BLOCK, BeamSensors
    sensors = BeamSensors(1e-4, 2e-2, seed=7)
    reference = np.random.default_rng(7)
    truth = BeamSample(1e-3, (2.0, 1.5), (0.4, 0.3), (5.0, 4.0))
    for k in range(2 * NOISE_BLOCK + 5):
        n = reference.standard_normal(3) * np.array([1e-4, 2e-2, 2e-2])
        r = sensors.read(truth)
        assert (r.theta, *r.currents) == (1e-3 + n[0], 2.0 + n[1], 1.5 + n[2]), k
        assert (r.flux_densities, r.voltages) == (truth.flux_densities, truth.voltages)


def test_saturation_monitor_counts_the_samples_beam_metrics_finds():
    """Per sample: the iron counts as saturated from the flux density where the BH curve's
    differential mu_r first drops below 100, the amplifier as limited from the knee of eq. (11),
    the beam as landed from its touchdown angle; one count per sample whichever coil it is."""
    from amb_core.amplifier import SATURATED_SLOPE
    from amb_core.beam.metrics import SaturationMonitor
    from amb_core.bh_curve import MU0
    rig = load_beam_scenario(SCENARIOS / "beam_voltage.yaml").rig
    # from the BH table itself: the first segment whose slope b is below 100 mu0
    b_deep = next(s.b_start for s in rig.bh.segments if s.b < 100 * MU0)
    knee = (1 - SATURATED_SLOPE) * rig.dc_link_voltage
    m = SaturationMonitor(rig)
    m.update(0.0, (0.99 * b_deep, 0.5), (0.0, 0.99 * knee))                  # nothing
    m.update(0.0, (0.5, -b_deep), (-knee, knee))                              # iron (coil 2), voltage (both)
    m.update(-rig.touchdown_angle, (1.01 * b_deep, 1.01 * b_deep), (0.0, 0.0))  # iron, on the stop
    assert m.counts() == {"samples iron saturated": 2, "samples at the voltage limit": 1,
                          "samples on a touchdown stop": 1}
