"""`amb-hil design --rig <hb or cb>.yaml`: the linearisation of each axis of a PM-biased bearing
(paper 002 eqs. 36-38, Table II) and the coil figures the controllers are designed with."""
from __future__ import annotations

import json

from amb_core.hybrid.rig import BearingRig, load_bearing_rig

from .tables import format_table


def axis_figures(rig: BearingRig) -> list[dict]:
    out = []
    for axis in rig.axes:
        m, d = axis.magnetics, axis.design_model()
        row = {"axis": axis.name, "k_i_n_per_a": d.k_i, "k_x_n_per_m": d.k_x, "k_B_n_per_t": d.k_B,
               "bias_flux_density_t": m.bias_flux_density, "inductance_h": d.inductance,
               "coil_time_constant_s": d.coil_time_constant, "flux_density_per_current_t_per_a": d.flux_density_per_current,
               "hall_position_gain_t_per_m": d.hall_position_gain, "mass_kg": d.mass,
               "turns": m.turns, "iron_reluctance_a_per_wb": m.iron_reluctance}
        if hasattr(m, "printed_k_B"):
            row["k_B_printed_formula_n_per_t"] = m.printed_k_B()
        out.append(row)
    return out


def main(args) -> int:
    rig = load_bearing_rig(args.rig)
    figures = axis_figures(rig)
    if args.json:
        print(json.dumps({"rig": rig.name, "bearing": rig.bearing, "axes": figures}, indent=2))
        return 0
    rows = [[f["axis"], f["k_i_n_per_a"], f["k_x_n_per_m"] / 1e3, f["k_B_n_per_t"], f["bias_flux_density_t"],
             f["inductance_h"] * 1e3, f["coil_time_constant_s"] * 1e3, f["hall_position_gain_t_per_m"]] for f in figures]
    print(format_table(["axis", "k_i [N/A]", "k_x [kN/m]", "k_B [N/T]", "B_v [T]", "L_h [mH]", "T_h [ms]",
                        "k_x/k_B [T/m]"], rows,
                       f"linearisation at the centre, paper 002 eqs. (36)-(38), rig {rig.name} ({rig.bearing})"))
    for f in figures:
        if "k_B_printed_formula_n_per_t" in f:
            print(f"{f['axis']}: k_B from eq. (6) is {f['k_B_n_per_t']:.4g} N/T; Table II's printed CBa formula "
                  f"gives {f['k_B_printed_formula_n_per_t']:.4g} N/T (see docs/reproduction.md)")
    return 0
