# Paper 000 §4.1, second case: current control with the current loop in the position
# controller (configuration b), Ts = 4 us. Lift-up from 0.95 theta_0, then a reference step.
name: beam_current4
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: current4
amplifier: current
estimators: [steady_state, ekf_saturation, ekf_classical]
duration: 0.06
plant_substeps: 2
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
