"""Seed 000's figures: paths, convergence and events (Figs. 3-6, Table 2), one column per plant."""

from pathlib import Path

import numpy as np

from formation_mj.plots import envelope, figure_row, plt, save
from formation_mj.recording import Outcome


def paths(outcomes: list[Outcome], path: Path) -> None:
    """Paths in the plane around the target, with the desired circle (Figs. 3(a)-6(a))."""
    spec = outcomes[0].result.spec
    law = spec.law
    fig, axes = figure_row(outcomes, f"{spec.name}: trajectories in the plane (cf. Figs. 3-6 (a))")
    phase = np.linspace(0, 2 * np.pi, 361)
    for ax, o in zip(axes, outcomes, strict=True):
        p = o.result.recording.columns["positions"]
        ax.plot(
            law.target[0] + law.radius * np.cos(phase),
            law.target[1] + law.radius * np.sin(phase),
            "k--",
            lw=1,
            label=f"desired circle r = {law.radius:g}",
        )
        ax.plot(*law.target, "k+", ms=10)
        for i in range(p.shape[1]):
            (line,) = ax.plot(p[:, i, 0], p[:, i, 1], lw=0.8, label=f"R{i + 1}")
            ax.plot(*p[0, i], "x", color=line.get_color(), ms=8)
            ax.plot(*p[-1, i], "o", mfc="none", color=line.get_color(), ms=8)
        ax.set(
            title=f"{o.result.plant} plant (x: start, o: end)",
            xlabel="x [m]",
            ylabel="y [m]",
            aspect="equal",
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    save(fig, path)


def convergence(outcomes: list[Outcome], path: Path) -> None:
    """|alpha_i - alpha_i*|, ||p_i - p_0|| and ||u_i|| over time (Figs. 3(b)-6(b))."""
    spec = outcomes[0].result.spec
    law = spec.law
    fig, grid = plt.subplots(
        3, len(outcomes), figsize=(7.5 * len(outcomes), 10), squeeze=False, sharex=True
    )
    fig.suptitle(f"{spec.name}: spacing, radius and control effort (cf. Figs. 3-6 (b))")
    for col, o in enumerate(outcomes):
        t, cols = o.result.recording.t, o.result.recording.columns
        spacing = np.abs(cols["alpha"] - np.array(law.desired_angles))
        effort = np.linalg.norm(cols["commands"], axis=-1)
        for i in range(spacing.shape[1]):
            radius = np.abs(cols["radius"][:, i] - law.radius)
            grid[0, col].semilogy(
                *envelope(t, np.maximum(spacing[:, i], 1e-12)), lw=0.8, label=f"R{i + 1}"
            )
            grid[1, col].semilogy(*envelope(t, np.maximum(radius, 1e-12)), lw=0.8)
            grid[2, col].semilogy(*envelope(t, np.maximum(effort[:, i], 1e-12)), lw=0.8)
        grid[0, col].set(title=f"{o.result.plant} plant", ylabel="|alpha_i - alpha_i*| [rad]")
        grid[1, col].set(ylabel=f"| ||p_i - p_0|| - r | [m], r = {law.radius:g}")
        grid[2, col].set(ylabel="||u_i|| [m/s]", xlabel="t [s]")
        grid[0, col].legend(fontsize=7, ncol=3)
        for ax in grid[:, col]:
            ax.grid(alpha=0.3, which="both")
    save(fig, path)


def events(outcomes: list[Outcome], path: Path) -> None:
    """When each robot computed (first 20 s) and the distribution of inter-event times (Table 2)."""
    spec = outcomes[0].result.spec
    fig, grid = plt.subplots(2, len(outcomes), figsize=(7.5 * len(outcomes), 7.5), squeeze=False)
    fig.suptitle(f"{spec.name}: events ({spec.law.trigger} schedule)")
    for col, o in enumerate(outcomes):
        t, events = o.result.recording.t, o.result.recording.columns["event"]
        early = t <= 20.0
        for i in range(events.shape[1]):
            when = t[early][events[early, i]]
            grid[0, col].plot(when, np.full(when.shape, i + 1), "|", ms=6)
        grid[0, col].set(
            title=f"{o.result.plant} plant: events in the first 20 s",
            xlabel="t [s]",
            ylabel="robot",
            yticks=range(1, events.shape[1] + 1),
        )
        gaps = np.concatenate(o.result.counts["inter_event_times"])
        if gaps.size:
            # from the shortest interval (one sample at the least): a fine grid's one-step
            # intervals are the histogram's point, not below its range
            grid[1, col].hist(gaps, bins=np.geomspace(gaps.min() * 0.99, gaps.max() * 1.01, 40))
            grid[1, col].set_xscale("log")
        mean = o.metrics["average_inter_event_period_s"]
        grid[1, col].axvline(mean, color="r", lw=1, label=f"mean {mean:.4g} s")
        grid[1, col].set(xlabel="inter-event time [s]", ylabel="count")
        grid[1, col].legend(fontsize=7)
    save(fig, path)


FIGURES = {"paths": paths, "convergence": convergence, "events": events}
