# Paper 000 §4.2: voltage control (configuration c), Ts = 20 us. Lift-up from 0.95 theta_0,
# then a reference step.
name: beam_voltage
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: voltage
amplifier: voltage
estimators: [steady_state, ekf_saturation, ekf_classical]
duration: 0.06
plant_substeps: 4
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
