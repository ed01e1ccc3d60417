"""Seed 004's figures: task-space errors (Figs. 5-6), the formation (Fig. 7), the estimates."""

from pathlib import Path

import numpy as np

from formation_mj.papers.taskspace.metrics import burst
from formation_mj.plots import figure_row, plt, save
from formation_mj.recording import Outcome


def _robot_style(i: int, m: int) -> dict:
    """Masters solid, slaves dashed (as Figs. 7, 10, 13)."""
    return {"ls": "-" if i < m else "--", "lw": 0.9}


def errors(outcomes: list[Outcome], path: Path) -> None:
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
    save(fig, path)


def formation(outcomes: list[Outcome], path: Path) -> None:
    """End-effector paths in the plane with the reference trajectory x_0(t), and the formation at
    the start and the end (Figs. 7, 10, 13): masters solid, slaves dashed."""
    spec = outcomes[0].result.spec
    m = spec.law.masters
    fig, axes = figure_row(outcomes, f"{spec.name}: task-space formation (cf. Fig. 7)")
    for ax, o in zip(axes, outcomes, strict=True):
        t, x = o.result.recording.t, o.result.recording.columns["x"]
        ref = spec.law.leader().path(t)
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
    save(fig, path)


def estimates(outcomes: list[Outcome], path: Path) -> None:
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
    save(fig, path)


def bursts(outcomes: list[Outcome], path: Path) -> None:
    """The reproduction finding per robot: theta-hat_k against time (one panel per robot, each
    link a line, the true lengths dotted) and the burst, max ||x-tilde dot_i|| after 15 s, beside
    the velocities claim's bound (one row per plant)."""
    spec = outcomes[0].result.spec
    from formation_mj.dynamics import arm_model  # the true lengths: the oracle's

    true = [arm_model(name).link_lengths for name in spec.robots.models]
    n = spec.robots.n
    cols_ = 5
    rows_ = -(-(n + 1) // cols_)  # the robots and the burst panel, five to a row
    fig, grid = plt.subplots(rows_ * len(outcomes), cols_,
                             figsize=(3.2 * cols_, 2.4 * rows_ * len(outcomes)),
                             squeeze=False)  # fmt: skip
    fig.suptitle(f"{spec.name}: link-length estimates per robot (true lengths dotted), "
                 "and the burst after 15 s")  # fmt: skip
    claim = next((c for c in spec.claims if c.signal == "velocity_agreement"), None)
    for row, o in enumerate(outcomes):
        panels = grid[row * rows_ : (row + 1) * rows_].ravel()
        t, cols = o.result.recording.t, o.result.recording.columns
        for i in range(n):
            ax = panels[i]
            for k, length in enumerate(true[i]):
                (line,) = ax.plot(t, cols["theta_k"][:, i, k], lw=0.8)
                ax.axhline(length, color=line.get_color(), ls=":", lw=0.8)
            ax.set_title(f"{o.result.plant}: R{i + 1} theta-hat_k [m]", fontsize=8)
            ax.tick_params(labelsize=6)
            ax.grid(alpha=0.3)
        for ax in panels[n + 1 :]:
            ax.axis("off")
        late = burst(o.result)["late_velocity_error"]
        ax = panels[n]
        ax.bar(np.arange(1, n + 1), np.maximum(late, 1e-12), color="tab:red")
        ax.set_yscale("log")
        if claim is not None:
            ax.axhline(claim.bound, color="k", ls="--", lw=0.8)
        ax.set_title("max ||x-tilde dot_i|| after 15 s", fontsize=8)
        ax.set_xlabel("robot", fontsize=7)
        ax.tick_params(labelsize=6)
    save(fig, path)


FIGURES = {"errors": errors, "formation": formation, "estimates": estimates, "bursts": bursts}
