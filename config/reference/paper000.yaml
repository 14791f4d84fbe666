# Published figures of paper 000 (Jastrzebski et al.) that this project reproduces.
# Appendix B, Table 2: closed-loop eigenvalues [1/s] as [real, imag] (one entry per conjugate pair).
table2:
  current2:
    regulator: [[-2390.0, 1380.0]]
    estimator: [[-2880.0, 2130.0]]
  current4:
    regulator: [[-2400.0, 0.0], [-1730.0, 1870.0], [-2180.0, 0.0]]
    estimator: [[-2780.0, 2630.0], [-5250.0, 0.0], [-5400.0, 0.0]]
  voltage:
    regulator: [[-1330.0, 0.0], [-681.0, 1160.0], [-140.0, 0.0]]
    estimator: [[-2750.0, 2740.0], [-5000.0, 0.0], [-5000.0, 0.0]]
# §4.1: minimum angle during the lift-up from 0.95 theta_0, printed as "rad"; the unit must be
# mrad (|theta| <= theta_0 = 3.1 mrad).
min_angle_liftup_mrad:
  current2: {ekf_saturation: -1.39, ekf_classical: -1.42}
  current4: {ekf_saturation: -1.00, ekf_classical: -1.01}
# Appendix A, Table 1: the linearisation figures that decide the turn count N (printed "2.280").
table1:
  current_stiffness_n_per_a: 340.0       # k_i
  position_stiffness_n_per_m: 1360000.0  # k_x
  inductance_h: 0.0426                   # L
