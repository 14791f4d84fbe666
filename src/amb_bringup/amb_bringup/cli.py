"""The amb-hil command. Subcommands are thin: they parse arguments, call amb_core, print."""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from amb_core.config import EXIT_CONFIG, ConfigError

from .cli_paths import repo_root, scenario_file

# paper 000 §4.1, configuration (b): lift-up and reference step, saturation EKF + LQ, as a node graph
DEMO_SCENARIO = "beam_current4"




def cmd_design(args) -> int:
    from . import design_report
    return design_report.main(args)


def cmd_sim(args) -> int:
    from . import sim_report
    return sim_report.main(args)


def cmd_compare(args) -> int:
    from . import bearing_report
    return bearing_report.compare_main(args)


def cmd_demo(args) -> int:
    from . import graph_run
    # the demo is a `run` with its options given: every other option of `run` keeps its default
    run_args = build_parser().parse_args(["run", str(scenario_file(DEMO_SCENARIO)), "--estimator", "ekf_saturation",
                                          "--out", args.out or str(Path("runs") / "demo.mcap"),
                                          "--plot", args.plot or str(Path("runs") / "demo.png"), "--force"])
    return graph_run.main(run_args)


def cmd_run(args) -> int:
    from . import graph_run
    return graph_run.main(args)


def cmd_report(args) -> int:
    from . import bag_report
    return bag_report.main(args)


def cmd_replay(args) -> int:
    from . import bag_replay
    return bag_replay.main(args)


def cmd_recover(args) -> int:
    from . import bag_recovery
    return bag_recovery.main(args)


def cmd_params(args) -> int:
    from . import graph_run
    return graph_run.params_main(args)


def cmd_reproduce(args) -> int:
    from . import reproduction
    return reproduction.main(args)


def cmd_test(args) -> int:
    root = repo_root()
    cmd = [sys.executable, "-m", "pytest", "-c", str(root / "pytest.ini"), "--rootdir", str(root), *args.pytest_args]
    if not any(not a.startswith("-") and Path(a.split("::")[0]).exists() for a in args.pytest_args):
        cmd.append(str(root / "tests"))
    return subprocess.call(cmd)


def cmd_bench(args) -> int:
    scripts = sorted(p for p in (repo_root() / "bench").glob("*.py") if not p.name.startswith("_"))
    status = 0
    for script in scripts:
        print(f"== {script.name}", flush=True)
        status |= subprocess.call([sys.executable, str(script)])
    return status


def add_graph_options(parser) -> None:
    """Options of a node graph run, shared by `run` and `params`."""
    parser.add_argument("scenario", help="scenario file, e.g. config/scenarios/beam_voltage.yaml")
    parser.add_argument("--estimator", help="estimator of the run (default ekf_saturation)")
    parser.add_argument("--free-running", type=float, metavar="HZ", help="free-running at HZ instead of lockstep")
    parser.add_argument("--realtime-priority", type=int, default=0, metavar="P",
                        help="run plant, estimator and controller under SCHED_FIFO priority P (1-99; needs "
                             "CAP_SYS_NICE or an rtprio limit; refused = a warning and ordinary scheduling)")
    parser.add_argument("--tick-spin", type=float, default=0.0, metavar="S",
                        help="free-running: poll the clock for the last S seconds before each tick instead of "
                             "sleeping (e.g. 0.0004: ticks on time to a few us, costs S x rate of a core)")
    parser.add_argument("--domain-id", type=int, metavar="N",
                        help="run the graph on ROS_DOMAIN_ID N, e.g. to join nodes of your own (default: a free "
                             "domain of its own, printed; docs/topics.md)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="amb-hil", description="AMB HIL: design, simulate and test magnetic-bearing control.")
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("design", help="LQ regulator and estimator of a setup: gains and closed-loop eigenvalues")
    d.add_argument("--rig", required=True, help="rig file, e.g. config/rigs/beam_saturating.yaml or config/rigs/hb.yaml")
    d.add_argument("--setup", help="setup name in the setups file: current2, current4, voltage, flux (beam rigs, required); "
                                   "a controller of config/setups/bearing_control.yaml (bearing rigs, optional)")
    d.add_argument("--setups", default=None, help="setups file (default: config/setups/beam_lq.yaml or bearing_control.yaml)")
    d.add_argument("--sample-time", type=float, help="bearing rigs: sample time of the controller design [s] (default 31.25e-6)")
    d.add_argument("--json", action="store_true", help="print JSON instead of tables")
    d.set_defaults(func=cmd_design)

    s = sub.add_parser("sim", help="offline closed-loop run of a scenario, with a metrics table")
    s.add_argument("scenario", nargs="+", help="scenario file(s), e.g. config/scenarios/beam_current4.yaml")
    s.add_argument("--estimator", action="append", help="run only this estimator (repeatable)")
    s.add_argument("--plot", help="write a PNG of angle and coil currents over time")
    s.add_argument("--out", help="record the run to this .mcap, as `run` does (one per estimator: <stem>_<estimator>.mcap)")
    s.add_argument("--force", action="store_true", help="overwrite an existing bag")
    s.add_argument("--json", action="store_true", help="print JSON instead of tables")
    s.set_defaults(func=cmd_sim)

    c = sub.add_parser("compare", help="paper 002 §V: every controller of a bearing scenario's `compare` list on each "
                                       "of its axes; metrics table, plots like Figs. 7, 9-12")
    c.add_argument("scenario", help="bearing scenario, e.g. config/scenarios/hb_x_paper_test.yaml")
    c.add_argument("--controller", action="append", help="compare only this controller (repeatable)")
    c.add_argument("--plot-dir", help="write one PNG per paper figure into this directory")
    c.add_argument("--json", action="store_true", help="print JSON instead of tables")
    c.set_defaults(func=cmd_compare)

    g = sub.add_parser("run", help="run a scenario as a ROS 2 node graph, recorded to MCAP; metrics from the bag")
    add_graph_options(g)
    g.add_argument("--out", help="bag path (default runs/<scenario>.mcap)")
    g.add_argument("--force", action="store_true", help="overwrite an existing bag")
    g.add_argument("--plot", help="write a PNG of the recorded run")
    g.add_argument("--trace", metavar="DIR", help="the nodes write their stage marks to DIR; print where each "
                                                  "sample's time went (hops, publishes, computation, period)")
    g.set_defaults(func=cmd_run)

    rp = sub.add_parser("report", help="a recorded run read back from its bag alone (configuration from its "
                                       "attachments): loop timing, metrics table, plot")
    rp.add_argument("bag", help="an .mcap written by `run`, `demo` or `sim --out`")
    rp.add_argument("--plot", help="write a PNG of the recorded run")
    rp.set_defaults(func=cmd_report)

    rr = sub.add_parser("replay", help="other estimators on a recorded beam run, offline (its measurements and "
                                       "commands): estimation errors beside the recorded estimator's")
    rr.add_argument("bag", help="an .mcap of a beam scenario written by `run`, `demo` or `sim --out`")
    rr.add_argument("--estimator", action="append", required=True, metavar="NAME",
                    help="estimator to replay (repeatable; the recorded one too, to check the replay)")
    rr.add_argument("--plot", help="write a PNG of every estimator's error against the true state over time")
    rr.set_defaults(func=cmd_replay)

    rc = sub.add_parser("recover", help="a finalized copy of a bag that was not closed (its recorder died, or it was "
                                         "cut short): everything up to its last complete record")
    rc.add_argument("bag", help="the .mcap (or a rosbag2 directory)")
    rc.add_argument("-o", "--out", help="the copy (default BAG.recovered.mcap beside it)")
    rc.add_argument("--force", action="store_true", help="overwrite the copy if it exists")
    rc.set_defaults(func=cmd_recover)

    q = sub.add_parser("params", help="write the ROS 2 parameters file of a scenario's nodes (for ros2 run)")
    add_graph_options(q)
    q.add_argument("--out", help="parameters file (default runs/<scenario>.params.yaml)")
    q.set_defaults(func=cmd_params)

    m = sub.add_parser("demo", help="the beam lift-up of paper 000 §4.1 (b) as a recorded node graph: "
                                    "metrics table, runs/demo.mcap, runs/demo.png")
    m.add_argument("--plot", help="PNG path (default runs/demo.png)")
    m.add_argument("--out", help="bag path (default runs/demo.mcap)")
    m.set_defaults(func=cmd_demo)

    r = sub.add_parser("reproduce", help="print our figures beside the papers' (paper 000 Table 2 and lift-up minima, paper 002 Tables I and II)")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_reproduce)

    b = sub.add_parser("bench", help="run the timing scripts of bench/ (figures, not pass/fail)")
    b.set_defaults(func=cmd_bench)

    t = sub.add_parser("test", help="run the whole test suite (pytest); extra arguments go to pytest")
    t.set_defaults(func=cmd_test)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["test"]:  # everything after `test` belongs to pytest, unparsed
        return cmd_test(argparse.Namespace(pytest_args=argv[1:]))
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"amb-hil: error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        print("amb-hil: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
