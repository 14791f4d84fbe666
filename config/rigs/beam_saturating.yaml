# Balancing-beam AMB of paper 000 (Jastrzebski et al.), Appendix A, Table 1.
kind: balancing_beam
name: beam_saturating

beam:
  inertia: 0.0093            # J [kg m^2]
  arm_length: 0.16           # r, pivot-to-actuator distance [m]
  touchdown_angle: 0.0031    # theta_0, touchdown stops at +-theta_0 [rad]
  max_angular_rate: 383.0    # thetadot_0, Bryson's-rule scale of the angular rate [rad/s]
  touchdown_restitution: 0.0 # velocity kept (reversed) when the beam hits a stop; 0 = inelastic

magnet:                      # one horseshoe electromagnet per beam end, identical
  turns: 560                 # N. Table 1 prints "2.280": two coils of 280 turns, see docs/reproduction.md
  pole_area: 1.08e-4         # S_air, area of one pole face [m^2]
  nominal_gap: 5.0e-4        # l0, air gap at theta = 0 [m]
  iron_path_length: 0.2      # l_Fe [m]
  coil_resistance: 2.0       # R [ohm]
  # Piecewise-linear BH curve of the iron, eq. (2): B = a + b*H from h_start [A/m] on
  # (a [T], b [T m/A]). The paper's curve (its Fig. 1) is not available. This default is a
  # soft magnetic steel: mu_r ~ 4000 up to 1.2 T, knee to 1.5 T at 1 kA/m, 1.8 T at
  # 10 kA/m, then the vacuum slope mu0. With l0 = 0.5 mm the bias i0 = 2 A already sits
  # in the knee (B ~ 1.29 T against 1.41 T with ideal iron) and the iron saturates well
  # below i_max = 10 A, as the paper requires.
  bh_curve:
    - {h_start: 0, a: 0, b: 0.005}
    - {h_start: 240, a: 1.105263158, b: 0.0003947368421}
    - {h_start: 1000, a: 1.466666667, b: 3.333333333e-05}
    - {h_start: 10000, a: 1.787433629, b: 1.256637061e-06}

amplifier:
  bias_current: 2.0          # i0 [A]
  max_current: 10.0          # i_max [A], Bryson's-rule scale
  dc_link_voltage: 150.0     # u_dc, limit of eq. (11) [V]
  current_loop_bandwidth: 2000.0   # omega_bw of the proportional current loop [rad/s]
  unipolar: true             # asymmetric half-bridges: coil currents in [0, i_max], they cannot reverse
