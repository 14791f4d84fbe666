# Published figures of paper 000 (Jastrzebski et al.) that this project reproduces.
# Appendix B, Table 2: closed-loop eigenvalues [1/s] as [real, imag] (one entry per conjugate pair).
table2:
  current2:
    regulator: [[-2.39e3, 1.38e3]]
    estimator: [[-2.88e3, 2.13e3]]
  current4:
    regulator: [[-2.40e3, 0.0], [-1.73e3, 1.87e3], [-2.18e3, 0.0]]
    estimator: [[-2.78e3, 2.63e3], [-5.25e3, 0.0], [-5.40e3, 0.0]]
  voltage:
    regulator: [[-1.33e3, 0.0], [-6.81e2, 1.16e3], [-1.40e2, 0.0]]
    estimator: [[-2.75e3, 2.74e3], [-5.00e3, 0.0], [-5.00e3, 0.0]]
# §4.1: minimum angle during the lift-up from 0.95 theta_0, printed as "rad"; the unit must be
# mrad (|theta| <= theta_0 = 3.1 mrad).
min_angle_liftup_mrad:
  current2: {ekf_saturation: -1.39, ekf_classical: -1.42}
  current4: {ekf_saturation: -1.00, ekf_classical: -1.01}
