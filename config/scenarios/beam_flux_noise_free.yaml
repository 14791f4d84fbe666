# beam_flux without sensor noise: what the flux observer and the EKF do when only the model
# and the loop count (overshoot, settling, static error), next to beam_flux's noisy figures.
name: beam_flux_noise_free
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: flux
amplifier: voltage
estimators: [flux_observer, ekf_saturation]
duration: 0.06
plant_substeps: 4
seed: 1
measurement_noise: false
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
