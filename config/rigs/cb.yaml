# Combined radial/thrust bearing (CB) of paper 002 (Liebfried & Hofmann), Table I.
# Radial axes x, y: "half an HB" (one side, eq. 5); axial axis z: one thrust disc (eq. 6).
# The whole PM flux crosses the thrust disc and then the radial poles (eq. 26).
kind: pm_biased_bearing
name: cb
bearing: combined

magnets:
  pm_flux: 708.9e-6          # Phi_PM,CB [Wb], Table I

# Turns and iron reluctances are not in the paper. The iron share of each control-flux path is
# taken as the HB's (mu0 A R_mFe = 0.62% of the air path, see hb.yaml) and w is chosen so that
# k_i matches Table II (CBr 61.60 N/A, CBa 57.56 N/A). The inductances follow from them.
radial:
  air_gap: 0.5e-3            # delta_r [m]
  pole_area: 3.47e-4         # A_delta,CB [m^2]
  leakage: 0.95              # k_s
  turns: 92.03               # w (effective)
  iron_reluctance: 7100.0   # R_mFe [A/Wb]
  coils_in_series: 1         # p of eq. (47): 1 for the CB
  reduced_mass: 1.56         # m_r,CB [kg], Table I
  coil_resistance: 0.26      # R_Cu [ohm], taken as the HB's
  eddy_time_constant: 1.0e-4 # [s], as the HB
  touchdown_clearance: 0.25e-3
  hall_sensors: true

axial:
  air_gap: 0.5e-3            # delta_a [m]
  disc_area: 38.2e-4         # A_s [m^2]
  leakage: 0.95              # k_s
  turns: 86.0                # w (effective)
  iron_reluctance: 1290.0   # R_mFez [A/Wb], eq. (35)
  coils_in_series: 1
  mass: 2.46                 # the thrust bearing moves the whole shaft, m [kg], Table I
  coil_resistance: 0.26
  # Thrust bearings suffer most from eddy currents (paper 002 §V); solid disc: a longer lag.
  eddy_time_constant: 3.0e-4 # [s]
  touchdown_clearance: 0.25e-3
  hall_sensors: true

converter:
  delay: 47.0e-6
  gain: 1.0
  voltage_limit: 60.0
