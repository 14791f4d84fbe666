"""`amb-hil design`: gains and closed-loop eigenvalues of one beam setup."""
from __future__ import annotations

import json

import numpy as np

from amb_core.beam.design import design_beam, ideal_source_check, load_setup
from amb_core.beam.rig import load_beam_rig
from amb_core.config import ConfigError, load_yaml

from .cli_paths import default_setups
from .tables import format_table


def complex_list(values) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def design_summary(d) -> dict:
    checks = list(d.checks)
    if d.setup.configuration == "current2":
        checks.append(ideal_source_check(d))
    return {
        "rig": d.rig.name, "setup": d.setup.name, "configuration": d.setup.configuration,
        "sample_time_s": d.sample_time,
        "states": list(d.model.state_names), "inputs": list(d.model.input_names), "outputs": list(d.model.output_names),
        "regulator_gain_K": d.K.tolist(), "estimator_gain_L": d.L.tolist(), "discrete_estimator_gain_M": d.M.tolist(),
        "regulator_eigenvalues": complex_list(d.regulator_poles),
        "estimator_eigenvalues": complex_list(d.estimator_poles),
        "closed_loop_checks": [{"plant": c.name, "max_real": c.max_real, "stable": c.stable,
                                "eigenvalues": complex_list(c.eigenvalues)} for c in checks],
    }


def slowest(eigenvalues, count: int = 3) -> str:
    """The rightmost eigenvalues (one of each conjugate pair): the ones that decide stability."""
    picked = sorted((complex(re_, abs(im)) for re_, im in eigenvalues), key=lambda z: -z.real)
    unique = []
    for z in picked:
        if not any(abs(z - u) < 1e-6 * max(1.0, abs(u)) for u in unique):
            unique.append(z)
    return ", ".join(f"{z.real:.4g}{f'±{z.imag:.4g}j' if z.imag else ''}" for z in unique[:count])


def print_design(s: dict) -> None:
    print(f"design {s['setup']} ({s['configuration']}) on rig {s['rig']}, Ts = {s['sample_time_s'] * 1e6:g} us")
    print(f"states {', '.join(s['states'])}; inputs {', '.join(s['inputs'])}; outputs {', '.join(s['outputs'])}")
    rows = []
    for kind in ("regulator", "estimator"):
        for re_, im in s[f"{kind}_eigenvalues"]:
            mag = float(np.hypot(re_, im))
            rows.append([kind, complex(re_, im), -re_ / mag if mag else 1.0, mag])
    print(format_table(["", "eigenvalue [1/s]", "damping", "frequency [rad/s]"], rows, "\nclosed-loop eigenvalues (design model)"))
    print("\nLQ gain K (u = -K x):")
    for row in s["regulator_gain_K"]:
        print("  " + "  ".join(f"{v:12.5g}" for v in row))
    print("estimator gain L (continuous):")
    for row in s["estimator_gain_L"]:
        print("  " + "  ".join(f"{v:12.5g}" for v in row))
    rows = [[c["plant"], c["max_real"], c["stable"], slowest(c["eigenvalues"])] for c in s["closed_loop_checks"]]
    print(format_table(["loop", "max Re [1/s]", "stable", "rightmost eigenvalues [1/s]"], rows,
                       "\nthe design on the plant it runs on (all eigenvalues: --json)"))
    for c in s["closed_loop_checks"]:
        if not c["stable"]:
            print(f"WARNING: {s['setup']} is linearly UNSTABLE on the {c['plant']}: eigenvalue real part {c['max_real']:+.1f} 1/s")


def main(args) -> int:
    if load_yaml(args.rig).text("kind", choices={"balancing_beam", "pm_biased_bearing"}) == "pm_biased_bearing":
        from . import bearing_design_report
        return bearing_design_report.main(args)
    if not args.setup:
        raise ConfigError(args.rig, "--setup", "required for a balancing_beam rig: current2, current4 or voltage")
    rig = load_beam_rig(args.rig)
    d = design_beam(rig, load_setup(args.setups or default_setups(), args.setup))
    summary = design_summary(d)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print_design(summary)
    return 0
