"""`amb-hil reproduce`: our figures beside paper 000's (Appendix B Table 2, §4 lift-up minima)."""
from __future__ import annotations

import json

import yaml

from amb_core.beam.closed_loop import run_beam
from amb_core.beam.design import design_beam, load_setup
from amb_core.beam.metrics import beam_metrics
from amb_core.beam.rig import load_beam_rig
from amb_core.beam.scenario import load_beam_scenario

from .cli_paths import default_setups, repo_root
from .tables import format_table

# scenarios whose lift-up stands for each configuration of the paper's §4.1; (a) on both plants
# it can mean: an ideal current source and the 2000 rad/s proportional current loop
LIFTUP_SCENARIOS = {"current2": ("beam_current2_ideal_source", "beam_current2"), "current4": ("beam_current4",)}


def published() -> dict:
    return yaml.safe_load((repo_root() / "config" / "reference" / "paper000.yaml").read_text())


def eigen_rows(ours, theirs):
    rows, pool = [], list(ours)
    for re_, im in theirs:
        t = complex(re_, im)
        best = min(pool, key=lambda z: abs(z - t))
        pool.remove(best)
        if im:
            pool.remove(min(pool, key=lambda z: abs(z - best.conjugate())))
        rows.append((t, best, abs(best.real - t.real) / abs(t.real), abs(abs(best.imag) - abs(t.imag)) / abs(t.imag) if im else 0.0))
    return rows


def table2_comparison(rig_path) -> list[dict]:
    rig = load_beam_rig(rig_path)
    out = []
    for setup, parts in published()["table2"].items():
        d = design_beam(rig, load_setup(default_setups(), setup))
        for part, theirs in parts.items():
            ours = d.regulator_poles if part == "regulator" else d.estimator_poles
            for t, o, e_re, e_im in eigen_rows(ours, theirs):
                out.append({"setup": setup, "part": part, "paper": [t.real, t.imag], "ours": [o.real, abs(o.imag)],
                            "rel_err_real": e_re, "rel_err_imag": e_im})
    return out


def liftup_comparison() -> list[dict]:
    out = []
    for setup, values in published()["min_angle_liftup_mrad"].items():
        for name in LIFTUP_SCENARIOS[setup]:
            scenario = load_beam_scenario(repo_root() / "config" / "scenarios" / f"{name}.yaml")
            design = design_beam(scenario.rig, scenario.setup)
            for estimator, paper in values.items():
                m = beam_metrics(run_beam(scenario, estimator, design))
                out.append({"setup": setup, "scenario": scenario.name, "estimator": estimator, "paper_mrad": paper,
                            "ours_mrad": m.min_angle_liftup_mrad, "stable": m.stable})
    return out


def main(args) -> int:
    rig = repo_root() / "config" / "rigs" / "beam_saturating.yaml"
    eig = table2_comparison(rig)
    lift = liftup_comparison()
    if args.json:
        print(json.dumps({"table2": eig, "min_angle_liftup": lift}, indent=2))
        return 0
    rows = [[e["setup"], e["part"], complex(*e["paper"]), complex(*e["ours"]), 100 * e["rel_err_real"],
             100 * e["rel_err_imag"]] for e in eig]
    print(format_table(["setup", "", "paper [1/s]", "ours [1/s]", "err Re [%]", "err Im [%]"], rows,
                       "Appendix B, Table 2: closed-loop eigenvalues (one per conjugate pair)"))
    rows = [[x["setup"], x["scenario"], x["estimator"], x["paper_mrad"], x["ours_mrad"], x["stable"]] for x in lift]
    print(format_table(["setup", "scenario", "estimator", "paper [mrad]", "ours [mrad]", "stable"], rows,
                       "\n§4.1: minimum angle during the lift-up from 0.95 theta_0"))
    return 0
