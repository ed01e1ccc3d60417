"""Figures in the style of the seed paper's Figs. 3-5, one column per plant (matplotlib, Agg)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from formation_mj.evaluate import Outcome
from formation_mj.metrics import pair_distances


def _columns(outcomes: list[Outcome], title: str):
    fig, axes = plt.subplots(1, len(outcomes), figsize=(8 * len(outcomes), 5.6), squeeze=False)
    fig.suptitle(title)
    return fig, axes[0]


def _save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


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
        alpha, ref = cols["alpha"], cols["alpha_star"][:, spec.law.leader - 1]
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
    _save(fig, path)


def errors(outcomes: list[Outcome], path: Path) -> None:
    """||alpha_i - alpha_i*|| and ||alpha_n - m|| over time (Fig. 4), log scale."""
    spec = outcomes[0].result.spec
    fig, axes = _columns(outcomes, f"{spec.name}: errors of the agents (cf. Fig. 4)")
    for ax, o in zip(axes, outcomes, strict=True):
        t, err = o.result.recording.t, o.result.recording.columns["error"]
        for i in range(err.shape[1]):
            ax.semilogy(t, np.maximum(err[:, i], 1e-12), lw=0.9, label=f"e{i + 1}")
        for c in spec.claims:
            if c.check == "below_after" and c.signal in ("leader_error", "formation_error"):
                ax.plot([c.after, t[-1]], [c.bound, c.bound], "r:", lw=1, label=f"{c.id} bound")
        ax.set(title=f"{o.result.plant} plant", xlabel="t [s]", ylabel="error [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    _save(fig, path)


def distances(outcomes: list[Outcome], path: Path) -> None:
    """Every pairwise front-point distance against d (Fig. 5), with a zoom on the closest pass."""
    spec = outcomes[0].result.spec
    fig, axes = _columns(outcomes, f"{spec.name}: distances among agents (cf. Fig. 5)")
    n = spec.robots.n
    labels = [f"R{i + 1}-R{j + 1}" for i, j in zip(*np.triu_indices(n, 1), strict=True)]
    for ax, o in zip(axes, outcomes, strict=True):
        t = o.result.recording.t
        dist = pair_distances(o.result.recording.columns["alpha"])
        for p in range(dist.shape[1]):
            ax.plot(t, dist[:, p], lw=0.8, label=labels[p])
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
    _save(fig, path)


def circle_paths(outcomes: list[Outcome], path: Path) -> None:
    """Paths in the plane around the target, with the desired circle (Figs. 3(a)-6(a))."""
    spec = outcomes[0].result.spec
    law = spec.law
    fig, axes = _columns(outcomes, f"{spec.name}: trajectories in the plane (cf. Figs. 3-6 (a))")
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
    _save(fig, path)


def circle_convergence(outcomes: list[Outcome], path: Path) -> None:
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
            grid[0, col].semilogy(t, np.maximum(spacing[:, i], 1e-12), lw=0.8, label=f"R{i + 1}")
            grid[1, col].semilogy(
                t, np.maximum(np.abs(cols["radius"][:, i] - law.radius), 1e-12), lw=0.8
            )
            grid[2, col].semilogy(t, np.maximum(effort[:, i], 1e-12), lw=0.8)
        grid[0, col].set(title=f"{o.result.plant} plant", ylabel="|alpha_i - alpha_i*| [rad]")
        grid[1, col].set(ylabel=f"| ||p_i - p_0|| - r | [m], r = {law.radius:g}")
        grid[2, col].set(ylabel="||u_i|| [m/s]", xlabel="t [s]")
        grid[0, col].legend(fontsize=7, ncol=3)
        for ax in grid[:, col]:
            ax.grid(alpha=0.3, which="both")
    _save(fig, path)


def circle_events(outcomes: list[Outcome], path: Path) -> None:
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
            grid[1, col].hist(gaps, bins=np.geomspace(max(gaps.min(), 1e-3), gaps.max() * 1.01, 40))
            grid[1, col].set_xscale("log")
        mean = o.metrics["average_inter_event_period_s"]
        grid[1, col].axvline(mean, color="r", lw=1, label=f"mean {mean:.4g} s")
        grid[1, col].set(xlabel="inter-event time [s]", ylabel="count")
        grid[1, col].legend(fontsize=7)
    _save(fig, path)


def _robot_style(i: int, m: int) -> dict:
    """Masters solid, slaves dashed (as Figs. 7, 10, 13)."""
    return {"ls": "-" if i < m else "--", "lw": 0.9}


def task_errors(outcomes: list[Outcome], path: Path) -> None:
    """||x-tilde_i|| and ||x-tilde dot_i|| of every robot over time (Figs. 5-6, 8-9, 11-12),
    log scale, with the claims' bounds."""
    spec = outcomes[0].result.spec
    m = spec.law.masters
    fig, grid = plt.subplots(2, len(outcomes), figsize=(8 * len(outcomes), 9), squeeze=False)
    fig.suptitle(f"{spec.name}: task-space position and velocity errors (cf. Figs. 5-6)")
    for col, o in enumerate(outcomes):
        t, cols = o.result.recording.t, o.result.recording.columns
        for row, (key, unit) in enumerate((("x_tilde", "m"), ("x_tilde_dot", "m/s"))):
            ax = grid[row, col]
            err = np.linalg.norm(cols[key], axis=-1)
            for i in range(err.shape[1]):
                ax.semilogy(
                    t, np.maximum(err[:, i], 1e-12), label=f"R{i + 1}", **_robot_style(i, m)
                )
            signal = "position_agreement" if row == 0 else "velocity_agreement"
            for c in spec.claims:
                if c.signal == signal and c.check == "below_after":
                    ax.plot([c.after, t[-1]], [c.bound, c.bound], "r:", lw=1.2, label=c.id)
            name = "x-tilde" if row == 0 else "x-tilde dot"
            ax.set(title=f"{o.result.plant} plant: ||{name}_i||", xlabel="t [s]",
                   ylabel=f"[{unit}]")  # fmt: skip
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=6, ncol=3)
    _save(fig, path)


def formation_plane(outcomes: list[Outcome], path: Path) -> None:
    """End-effector paths in the plane with the reference trajectory x_0(t), and the formation at
    the start and the end (Figs. 7, 10, 13): masters solid, slaves dashed."""
    spec = outcomes[0].result.spec
    m = spec.law.masters
    fig, axes = _columns(outcomes, f"{spec.name}: task-space formation (cf. Fig. 7)")
    for ax, o in zip(axes, outcomes, strict=True):
        t, x = o.result.recording.t, o.result.recording.columns["x"]
        c, r, w = spec.law.leader_center, spec.law.leader_radius, spec.law.leader_rate
        ref = np.column_stack([c[0] + r * np.sin(w * t), c[1] - r * np.cos(w * t)])
        ax.plot(ref[:, 0], ref[:, 1], "k", lw=2.5, alpha=0.5, label="x_0(t)")
        ax.plot(*ref[-1], "k*", ms=14)
        for i in range(x.shape[1]):
            (line,) = ax.plot(x[:, i, 0], x[:, i, 1], label=f"R{i + 1}", **_robot_style(i, m))
            ax.plot(*x[0, i], "x", color=line.get_color(), ms=6)
            ax.plot(*x[-1, i], "D" if i < m else "o", color=line.get_color(), ms=5)
        ax.set(title=f"{o.result.plant} plant: x marks t = 0, filled marks t = {t[-1]:.0f} s",
               xlabel="x [m]", ylabel="y [m]", aspect="equal")  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=2, loc="upper left")
        inset = ax.inset_axes([0.62, 0.02, 0.36, 0.36])
        end = x[-1]
        inset.plot(*ref[-1], "k*", ms=10)
        inset.plot(end[:m, 0], end[:m, 1], "D", ms=4, label="masters")
        inset.plot(end[m:, 0], end[m:, 1], "o", ms=4, label="slaves")
        inset.set_title("formation at the end", fontsize=7)
        inset.set_aspect("equal")
        inset.tick_params(labelsize=6)
    _save(fig, path)


def taskspace_estimates(outcomes: list[Outcome], path: Path) -> None:
    """The adaptive gains beta, the estimators' formation error, the link-length estimates and
    how far Theorem 2's V_1 climbs back above its running minimum after t_1."""
    spec = outcomes[0].result.spec
    m = spec.law.masters
    fig, grid = plt.subplots(2, 2 * len(outcomes), figsize=(8 * len(outcomes), 8), squeeze=False)
    fig.suptitle(f"{spec.name}: estimators and adaptation")
    for col, o in enumerate(outcomes):
        t, cols = o.result.recording.t, o.result.recording.columns
        a, b = grid[0, 2 * col], grid[0, 2 * col + 1]
        for layer, name in enumerate(("beta_1/4", "beta_2/5", "beta_3/6")):
            a.semilogy(t, np.maximum(cols["beta"][:, :, layer].max(axis=1), 1e-12), label=name)
        a.set(title=f"{o.result.plant}: adaptive gains (max over robots)", xlabel="t [s]")
        a.legend(fontsize=7)
        b.semilogy(t, np.maximum(o.series["estimate_error"], 1e-16), "k", lw=0.9)
        b.set(title="estimators' own formation error [m]", xlabel="t [s]")
        c, d = grid[1, 2 * col], grid[1, 2 * col + 1]
        theta = cols["theta_k"]
        for i in range(theta.shape[1]):
            for k in range(theta.shape[2]):
                if not np.isnan(theta[0, i, k]):
                    c.plot(t, theta[:, i, k], lw=0.7, **({"ls": "-"} if i < m else {"ls": "--"}))
        c.set(title="link-length estimates theta-hat_k [m]", xlabel="t [s]")
        d.semilogy(t, np.maximum(o.series["lyapunov_rise"], 1e-16), "k", lw=0.9)
        d.set(title="V_1 rise above its running minimum / V_1(t_1)", xlabel="t [s]")
        for ax in (a, b, c, d):
            ax.grid(alpha=0.3, which="both")
    _save(fig, path)


FIGURES = {
    "tvf": {"trajectories": trajectories, "errors": errors, "distances": distances},
    "circle": {"paths": circle_paths, "convergence": circle_convergence, "events": circle_events},
    "taskspace": {
        "errors": task_errors,
        "formation": formation_plane,
        "estimates": taskspace_estimates,
    },
}


def write_all(outcomes: list[Outcome], folder: Path, prefix: str = "") -> list[Path]:
    """Every figure of a scenario into ``folder``; returns the PNG paths."""
    paths = []
    for name, draw in FIGURES[outcomes[0].result.spec.law.kind].items():
        path = folder / f"{prefix}{name}.png"
        draw(outcomes, path)
        paths.append(path)
    return paths
