# Paper 000 §4.1, first case: current control, position loop on (theta, theta_dot) only
# (configuration a), Ts = 20 us, on an ideal current source: the coil currents follow their
# references instantly. The paper's (a) results need such a plant; with the 2000 rad/s
# current loop the same design is linearly unstable (see beam_current2.yaml, docs/reproduction.md).
name: beam_current2_ideal_source
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: current2
amplifier: ideal_current
estimators: [steady_state, ekf_saturation, ekf_classical]
duration: 0.06
plant_substeps: 4
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
