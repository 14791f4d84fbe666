# The five-axis rotor of paper 002 (Fig. 1): HB x/y and CB x/y/z in one graph, each axis with
# its own controller, all recorded in one bag. Axes are decoupled (reduced masses, §II); the
# command step and the disturbance force act on every axis at once.
kind: bearing_test
name: rotor_5axis
setups: ../setups/bearing_control.yaml
sample_time: 31.25e-6
duration: 2.5
plant_substeps: 2
seed: 1
noise:
  position: 5.0e-8
  current: 2.0e-3
  flux_density: 1.0e-4
axes:
  hb.x: {rig: ../rigs/hb.yaml, axis: x, controller: b_control_so}
  hb.y: {rig: ../rigs/hb.yaml, axis: y, controller: b_control_so}
  cb.x: {rig: ../rigs/cb.yaml, axis: x, controller: b_control_so}
  cb.y: {rig: ../rigs/cb.yaml, axis: y, controller: b_control_so}
  cb.z: {rig: ../rigs/cb.yaml, axis: z, controller: b_control_so}   # I-control loses the thrust axis to its eddy currents (§V)
compare: [i_control, b_control_so]
test:
  reference_step: {time: 0.05, displacement: 10.0e-6}
  disturbance_step: {time: 1.5, force: 5.0}
