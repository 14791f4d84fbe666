# Paper 002 §III-V: the HB's x axis, a 10 um command step, then a 5 N disturbance force step at
# t = 1.5 s. `amb-hil sim` runs the configured controller; `amb-hil compare` runs every
# controller of `compare` (Figs. 7, 9-12).
kind: bearing_test
name: hb_x_paper_test
setups: ../setups/bearing_control.yaml
sample_time: 31.25e-6        # 32 kHz; T_t = 47 us is then 1.5 samples (computation + PWM)
duration: 2.5
plant_substeps: 2
seed: 1
noise:                       # sensor noise std; not in the paper
  position: 5.0e-8           # [m]
  current: 2.0e-3            # [A]
  flux_density: 1.0e-4       # [T]
axes:
  hb.x: {rig: ../rigs/hb.yaml, axis: x, controller: b_control_so}
compare: [i_control, b_control_ao, b_control_so, ss_funnel, ss_butterworth, ss_optimal]
test:
  reference_step: {time: 0.05, displacement: 10.0e-6}
  disturbance_step: {time: 1.5, force: 5.0}
