# Paper 000 §4.1, first case (configuration a) on the plant the rig really has: a proportional
# current loop of omega_bw = 2000 rad/s with the eq. (11) voltage limit. The design ignores
# that loop; `amb-hil design` reports the loop linearly unstable with it (about +16 1/s).
name: beam_current2
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: current2
amplifier: current
estimators: [steady_state, ekf_saturation, ekf_classical]
duration: 0.06
plant_substeps: 4
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
