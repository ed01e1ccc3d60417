"""Seed 003's figures: u_i and the relative phases over iterations (Fig. 2), each follower's
interval estimate against the truth, and snapshots of the team on the circle (Fig. 1); one column
per plant."""

from pathlib import Path

import numpy as np

from formation_mj.papers.pausego.metrics import pursuit_gaps, rem
from formation_mj.plots import figure_row, plt, save
from formation_mj.recording import Outcome


def control(outcomes: list[Outcome], path: Path) -> None:
    """Above: u_i commanded (lines) and moved (dots) per iteration; below: Theta_{i,i-1} against
    2 pi / N (Fig. 2)."""
    spec = outcomes[0].result.spec
    fig, grid = plt.subplots(
        2, len(outcomes), figsize=(7 * len(outcomes), 8), squeeze=False, sharex=True
    )
    fig.suptitle(f"{spec.name}: control and relative phases per iteration (cf. Fig. 2)")
    for top, bottom, o in zip(grid[0], grid[1], outcomes, strict=True):
        cols = o.result.recording.columns
        k = np.arange(len(o.result.recording.t))
        gaps = pursuit_gaps(o.result)
        for i in range(cols["commands"].shape[1]):
            (line,) = top.step(k, cols["commands"][:, i], where="post", label=f"u{i + 1}")
            # the go of iteration k is seen at k + 1
            top.plot(k[:-1] + 0.5, cols["moved"][1:, i], ".", color=line.get_color(), ms=4)
            if i:
                bottom.plot(k, gaps[:, i], "-o", ms=3, label=f"Theta {i + 1},{i}")
        bottom.plot(k, cols["spacing"][:, 0], "k-.", lw=1, label="2 pi / N")
        top.set(title=f"{o.result.plant} plant (dots: phase moved)", ylabel="u_i [rad]")
        bottom.set(xlabel="iteration k", ylabel="relative phase [rad]")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    save(fig, path)


def estimates(outcomes: list[Outcome], path: Path) -> None:
    """Each follower's estimate Gamma_{i,i-1}(kp | kp) (shaded pieces) and the true xi_{i,i-1}."""
    spec = outcomes[0].result.spec
    fig, axes = figure_row(outcomes, f"{spec.name}: interval estimates of the pursuant (9)")
    for ax, o in zip(axes, outcomes, strict=True):
        cols = o.result.recording.columns
        pieces, xi = cols["pursuit"], rem(pursuit_gaps(o.result))
        for i in range(1, pieces.shape[1]):
            color = f"C{i}"
            for k in range(len(pieces)):
                for lo, hi in pieces[k, i]:
                    if np.isfinite(lo):
                        ax.fill_between([k - 0.4, k + 0.4], lo, hi, color=color, alpha=0.3, lw=0)
            ax.plot(np.arange(len(xi)), xi[:, i], "o-", color=color, ms=3, lw=0.8,
                    label=f"true xi {i + 1},{i}")  # fmt: skip
        ax.set(
            title=f"{o.result.plant} plant",
            xlabel="iteration k",
            ylabel="relative phase [rad]",
            ylim=(-np.pi, np.pi),
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, path)


def snapshots(outcomes: list[Outcome], path: Path, every_s: float = 200.0) -> None:
    """The team on the circle every ``every_s`` seconds (Fig. 1's 200 s), one row per plant."""
    spec = outcomes[0].result.spec
    t0 = outcomes[0].result.recording.t
    marks = [int(np.searchsorted(t0, s)) for s in np.arange(0, t0[-1] + 1e-9, every_s)]
    fig, grid = plt.subplots(
        len(outcomes), len(marks), figsize=(2.2 * len(marks), 2.4 * len(outcomes)), squeeze=False
    )
    fig.suptitle(f"{spec.name}: snapshots every {every_s:g} s (cf. Fig. 1)")
    radius = spec.robots.track.radius
    ring = np.linspace(0, 2 * np.pi, 181)
    for row, o in zip(grid, outcomes, strict=True):
        xy = o.result.recording.columns["positions"]
        for ax, k in zip(row, marks, strict=True):
            ax.plot(radius * np.cos(ring), radius * np.sin(ring), "k-", lw=2)
            for i in range(xy.shape[1]):
                ax.add_patch(plt.Circle(xy[k, i], spec.robots.track.body / 2, color=f"C{i}"))
                ax.annotate(str(i + 1), xy[k, i], ha="center", va="center", fontsize=7)
            ax.set(aspect="equal", xticks=[], yticks=[], xlim=(-1, 1), ylim=(-1, 1))
            ax.set_title(f"{o.result.plant}, {t0[k]:.0f} s", fontsize=8)
    save(fig, path)


FIGURES = {"control": control, "estimates": estimates, "snapshots": snapshots}
