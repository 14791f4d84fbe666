"""PNG plots of beam runs: angle and coil currents over time (like paper 000 Figs. 2-7)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_beam_runs(scenario_runs, path: str) -> None:
    columns = len(scenario_runs)
    fig, axes = plt.subplots(2, columns, figsize=(6.5 * columns, 6.5), sharex="col", squeeze=False)
    for col, (scenario, runs) in enumerate(scenario_runs):
        ax_angle, ax_current = axes[0, col], axes[1, col]
        for run in runs:
            t_ms = run.time * 1e3
            line, = ax_angle.plot(t_ms, run.true_state[:, 0] * 1e3, lw=1.0, label=run.estimator)
            ax_current.plot(t_ms, run.true_currents[:, 0], lw=0.8, color=line.get_color(), label=f"{run.estimator} i1")
            ax_current.plot(t_ms, run.true_currents[:, 1], lw=0.8, ls="--", color=line.get_color(), label=f"{run.estimator} i2")
        if runs:
            ax_angle.plot(runs[0].time * 1e3, runs[0].reference * 1e3, color="k", lw=0.8, ls=":", label="reference")
        limit = scenario.rig.touchdown_angle * 1e3
        ax_angle.axhline(limit, color="grey", lw=0.5)
        ax_angle.axhline(-limit, color="grey", lw=0.5)
        ax_angle.set_title(f"{scenario.name} ({scenario.setup.configuration}, {scenario.amplifier.value} amplifier)")
        ax_angle.set_ylabel("tilt angle [mrad]")
        ax_current.set_ylabel("coil current [A]")
        ax_current.set_xlabel("time [ms]")
        ax_angle.legend(fontsize=7)
        ax_current.legend(fontsize=6, ncol=2)
        for ax in (ax_angle, ax_current):
            ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_estimation_errors(runs, path: str) -> None:
    """One panel per design state: each run's estimate minus the true state over time (runs of
    one recording with different estimators, amb_bringup.bag_replay)."""
    names = runs[0].design.model.state_names
    fig, axes = plt.subplots(len(names), 1, figsize=(8.0, 2.0 * len(names)), sharex=True, squeeze=False)
    for i, (ax, name) in enumerate(zip(axes[:, 0], names)):
        for run in runs:
            ax.plot(run.time * 1e3, run.estimate[:, i] - run.true_design_state[:, i], lw=0.7, label=run.estimator)
        ax.set_ylabel(f"error {name}")
        ax.grid(True, lw=0.3)
    axes[0, 0].set_title(f"{runs[0].scenario.name}: estimate minus true state")
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("time [ms]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
