# Paper 000 §2.1.3: flux control (configuration d) on voltage amplifiers, Ts = 20 us: the flux
# observer of eq. (15) against the EKF with the saturation model. Lift-up from 0.95 theta_0,
# then a reference step, as beam_voltage.
name: beam_flux
rig: ../rigs/beam_saturating.yaml
setups: ../setups/beam_lq.yaml
setup: flux
amplifier: voltage
estimators: [flux_observer, ekf_saturation]
duration: 0.06
plant_substeps: 4
seed: 1
test:
  initial_angle_fraction: 0.95
  reference_steps:
    - {time: 0.03, angle_fraction: 0.3}
