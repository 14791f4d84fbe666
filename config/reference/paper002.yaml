# Published figures of paper 002 (Liebfried & Hofmann) that this project reproduces.
# Table II: linearisation at the bearing centre. Units: k_i [N/A], k_x [N/m] (the table's
# "N/m" row prints kN/m figures), k_B [N/T].
table2:
  hb.x:  {k_i: 38.30, k_x: 217200.0, k_B: 275.5}
  cb.x:  {k_i: 61.60, k_x: 288300.0, k_B: 278.9}
  cb.z:  {k_i: 57.56, k_x: 104700.0, k_B: 252.3}
# Table I: bias flux densities [T] (two digits in the paper).
table1_bias_flux_density:
  hb.x: 0.39
  cb.x: 0.51
# Fig. 5: the HB parameters the cascaded current control is designed with.
fig5:
  k_i: 37.9          # [N/A]
  k_x: 213000.0      # [N/m]
  mass: 1.56         # m_r [kg]
  inductance: 3.5e-3 # L_h [H]
  resistance: 0.26   # R_Cu [ohm]
  vsc_delay: 47.0e-6 # T_t [s]
