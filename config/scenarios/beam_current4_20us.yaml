# Configuration (b) of paper 000 §4.1 sampled at 20 us instead of the 4 us the paper needed.
name: beam_current4_20us
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: current4_20us
amplifier: current
estimators: [steady_state, ekf_saturation, ekf_classical]
duration: 0.06
plant_substeps: 8
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
