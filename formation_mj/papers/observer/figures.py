"""Seed 002's figures: the square around the leader in the plane (cf. Fig. 3.11), the objectives'
errors over time, and the observers beside the leader's velocities; one column per plant."""

from pathlib import Path

import numpy as np

from formation_mj.plots import envelope, figure_row, plt, save
from formation_mj.recording import Outcome


def formation(outcomes: list[Outcome], path: Path) -> None:
    """Top: robot paths, the leader's path and the square at six instants, with its centroid.
    Bottom: the same robots seen from the leader, x_i - x_0, against their places p_i (3.7):
    what is left of the formation error, the line's lateral offset included."""
    spec = outcomes[0].result.spec
    fig, grid = plt.subplots(2, len(outcomes), figsize=(8 * len(outcomes), 11), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 2]})  # fmt: skip
    fig.suptitle(f"{spec.name}: the square around the virtual leader (cf. Fig. 3.11)")
    places = np.array(spec.law.offsets)
    for ax, rel, o in zip(grid[0], grid[1], outcomes, strict=True):
        cols = o.result.recording.columns
        xy, lead = cols["positions"], cols["leader"]
        ax.plot(lead[:, 0], lead[:, 1], "k--", lw=1, label="virtual leader (x_0, y_0)")
        marks = np.linspace(0, len(xy) - 1, 6).astype(int)
        seen = xy - lead[:, None, :2]
        for i in range(xy.shape[1]):
            (line,) = ax.plot(xy[:, i, 0], xy[:, i, 1], lw=0.8, label=f"R{i + 1}")
            ax.plot(*xy[0, i], "x", color=line.get_color(), ms=8)
            rel.plot(seen[:, i, 0], seen[:, i, 1], lw=0.8, color=line.get_color())
            rel.plot(*seen[0, i], "x", color=line.get_color(), ms=8)
            rel.plot(*seen[-1, i], "o", color=line.get_color(), ms=5)
            rel.plot(*places[i], "s", mfc="none", color=line.get_color(), ms=10)
        for k in marks:
            ring = np.vstack([xy[k], xy[k, :1]])
            ax.plot(ring[:, 0], ring[:, 1], color="0.5", lw=0.6)
            ax.plot(*xy[k].mean(axis=0), "+", color="0.3", ms=7)
            ax.plot(*lead[k, :2], "ko", ms=3)
        rel.plot(0, 0, "k+", ms=10)
        ax.set(title=f"{o.result.plant} plant; grey: the robots at six instants, +: centroid",
               xlabel="x [m]", ylabel="y [m]")  # fmt: skip
        ax.set_aspect("equal", adjustable="datalim")  # a long line keeps a readable box
        rel.set(title="seen from the leader (+): x: start, o: end, squares: the places p_i",
                xlabel="x_i - x_0 [m]", ylabel="y_i - y_0 [m]", aspect="equal")  # fmt: skip
        for a in (ax, rel):
            a.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    save(fig, path)


def errors(outcomes: list[Outcome], path: Path) -> None:
    """The objectives (3.7), (3.11), (3.12), the observers and the lateral error, log scale, with
    the claims' bounds."""
    spec = outcomes[0].result.spec
    fig, axes = figure_row(outcomes, f"{spec.name}: the objectives' errors")
    names = (
        "observer_error",
        "heading_error",
        "formation_error",
        "centroid_error",
        "lateral_error",
    )
    for ax, o in zip(axes, outcomes, strict=True):
        t = o.result.recording.t
        for name in names:
            ax.semilogy(*envelope(t, np.maximum(o.series[name], 1e-12)), lw=0.9, label=name)
        for c in spec.claims:
            if c.check == "below_after":
                ax.plot([c.after, t[-1]], [c.bound, c.bound], ":", lw=1, label=f"{c.id} bound")
        ax.set(title=f"{o.result.plant} plant", xlabel="t [s]",
               ylabel="error [m, rad, rad/s or m/s]")  # fmt: skip
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    save(fig, path)


def observers(outcomes: list[Outcome], path: Path) -> None:
    """zeta_1i beside omega_0 and zeta_2i beside v_0."""
    spec = outcomes[0].result.spec
    fig, grid = plt.subplots(2, len(outcomes), figsize=(8 * len(outcomes), 7), squeeze=False)
    fig.suptitle(f"{spec.name}: the distributed observers of the leader's velocities")
    for col, o in zip(grid.T, outcomes, strict=True):
        t, cols = o.result.recording.t, o.result.recording.columns
        for ax, k, ref, label in ((col[0], 0, 4, "omega [rad/s]"), (col[1], 1, 3, "v [m/s]")):
            ax.plot(t, cols["leader"][:, ref], "k--", lw=1.2, label="leader")
            for i in range(cols["zeta"].shape[2]):
                ax.plot(t, cols["zeta"][:, k, i], lw=0.8, label=f"zeta_{k + 1},{i + 1}")
            ax.set(title=f"{o.result.plant} plant", xlabel="t [s]", ylabel=label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    save(fig, path)


FIGURES = {"formation": formation, "errors": errors, "observers": observers}
