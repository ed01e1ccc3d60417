"""Seed 001's figures: front-point paths, errors and distances (Figs. 3-5), one column per plant."""

from pathlib import Path

import numpy as np

from formation_mj.geometry import pair_distances
from formation_mj.plots import envelope, figure_row, plt, save
from formation_mj.recording import Outcome


def trajectories(outcomes: list[Outcome], path: Path, zoom_s: float = 5.0) -> None:
    """Front-point paths in the plane with the desired trajectory (Fig. 3); below, the first
    seconds, where paths cross and the repulsive fields act."""
    spec = outcomes[0].result.spec
    fig, grid = plt.subplots(
        2,
        len(outcomes),
        figsize=(7.5 * len(outcomes), 11),
        squeeze=False,
        gridspec_kw={"height_ratios": [3, 2]},
    )
    fig.suptitle(f"{spec.name}: front points in the plane (cf. Fig. 3)")
    for ax, zoom, o in zip(grid[0], grid[1], outcomes, strict=True):
        t, cols = o.result.recording.t, o.result.recording.columns
        alpha, ref = cols["front_points"], cols["front_points_desired"][:, spec.law.leader - 1]
        ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="desired trajectory m(t)")
        marks = np.linspace(0, len(alpha) - 1, 6).astype(int)[1:]
        early = t <= zoom_s
        for i in range(alpha.shape[1]):
            (line,) = ax.plot(alpha[:, i, 0], alpha[:, i, 1], lw=0.9, label=f"R{i + 1}")
            color = line.get_color()
            ax.plot(*alpha[0, i], "x", color=color, ms=8)
            ax.plot(alpha[marks, i, 0], alpha[marks, i, 1], "o", mfc="none", color=color)
            zoom.plot(alpha[early, i, 0], alpha[early, i, 1], lw=0.9, color=color)
            zoom.plot(*alpha[0, i], "x", color=color, ms=8)
            zoom.add_patch(plt.Circle(alpha[0, i], spec.law.d / 2, fill=False, ls=":", color=color))
        for k in marks:  # the formation at a few instants
            for e in spec.law.edges:
                a, b = alpha[k, e.source - 1], alpha[k, e.to - 1]
                ax.plot([a[0], b[0]], [a[1], b[1]], color="0.6", lw=0.5)
        ax.set(title=f"{o.result.plant} plant", xlabel="x [m]", ylabel="y [m]", aspect="equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        zoom.set(
            title=f"first {zoom_s:g} s; dotted: discs of radius d/2 at t = 0",
            xlabel="x [m]",
            ylabel="y [m]",
            aspect="equal",
        )
        zoom.grid(alpha=0.3)
    save(fig, path)


def errors(outcomes: list[Outcome], path: Path) -> None:
    """||alpha_i - alpha_i*|| and ||alpha_n - m|| over time (Fig. 4), log scale."""
    spec = outcomes[0].result.spec
    fig, axes = figure_row(outcomes, f"{spec.name}: errors of the agents (cf. Fig. 4)")
    for ax, o in zip(axes, outcomes, strict=True):
        t, err = o.result.recording.t, o.result.recording.columns["error"]
        for i in range(err.shape[1]):
            ax.semilogy(*envelope(t, np.maximum(err[:, i], 1e-12)), lw=0.9, label=f"e{i + 1}")
        for c in spec.claims:
            if c.check == "below_after" and c.signal in ("leader_error", "formation_error"):
                ax.plot([c.after, t[-1]], [c.bound, c.bound], "r:", lw=1, label=f"{c.id} bound")
        ax.set(title=f"{o.result.plant} plant", xlabel="t [s]", ylabel="error [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    save(fig, path)


def distances(outcomes: list[Outcome], path: Path) -> None:
    """Every pairwise front-point distance against d (Fig. 5), with a zoom on the closest pass."""
    spec = outcomes[0].result.spec
    fig, axes = figure_row(outcomes, f"{spec.name}: distances among agents (cf. Fig. 5)")
    n = spec.robots.n
    labels = [f"R{i + 1}-R{j + 1}" for i, j in zip(*np.triu_indices(n, 1), strict=True)]
    for ax, o in zip(axes, outcomes, strict=True):
        t = o.result.recording.t
        dist = pair_distances(o.result.recording.columns["front_points"])
        for p in range(dist.shape[1]):
            ax.plot(*envelope(t, dist[:, p]), lw=0.8, label=labels[p])
        ax.axhline(spec.law.d, color="r", ls="--", lw=1, label="d")
        ax.set(
            title=f"{o.result.plant} plant, min {dist.min():.4f} m",
            xlabel="t [s]",
            ylabel="||alpha_i - alpha_j|| [m]",
            ylim=(0, None),
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=4, loc="lower right")
        k = int(np.argmin(dist.min(axis=1)))
        window = np.abs(t - t[k]) <= 1.5  # seconds either side of the closest pass
        inset = ax.inset_axes([0.55, 0.62, 0.4, 0.3])
        inset.plot(t[window], dist[window].min(axis=1), "k", lw=0.8)
        inset.axhline(spec.law.d, color="r", ls="--", lw=0.8)
        inset.set_title(f"closest pass, t = {t[k]:.2f} s", fontsize=7)
        inset.set_xlabel("t [s]", fontsize=6)
        inset.set_ylabel("min distance [m]", fontsize=6)
        inset.tick_params(labelsize=6)
    save(fig, path)


FIGURES = {"trajectories": trajectories, "errors": errors, "distances": distances}
