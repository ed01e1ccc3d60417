"""Seed 002's sweep report, the dissertation's study: settling-time maps over two gains (one per
topology), the best gains of each topology, the spectrum of each graph with the predicted and
measured convergence rates, and how often the Hurwitz prediction called stability right.

It reads a sweep's rows and its plan (one scenario dict per grid point, ``sweep.plan``), never
the runs themselves: the report of a resumed sweep is the report of an uninterrupted one.
"""

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from formation_mj.formatting import fmt
from formation_mj.papers.observer.config import ObserverConfig
from formation_mj.papers.observer.reference import turn_rate
from formation_mj.papers.observer.spectrum import eigenvalues, laplacian, predict

GAINS = ("k_omega", "k_zeta", "mu", "k1", "k2")


def points(rows: list[dict], record: dict) -> list[dict]:
    """One entry per run: its topology, gains, graph, prediction and metrics (None for a failed
    run); what depends on the grid point alone is computed once per point."""
    per_point = len(record["seeds"])
    grid: dict[int, dict] = {}
    out = []
    for row in rows:
        point = row["job"] // per_point
        if point not in grid:
            grid[point] = _point(record["specs"][point], record["plant"])
        metrics = None if row.get("error") else row["metrics"]
        measured = bool(metrics and metrics["stable_measured"])  # a failed run did not converge
        out.append({**grid[point], "metrics": metrics, "measured": measured})
    return out


def _point(scenario: dict, plant: str) -> dict:
    """A grid point's topology name, gains, graph (a, b) and linearised prediction."""
    law, run = scenario["law"], scenario["run"]
    config = ObserverConfig.model_validate(law)
    a, b = config.graph(len(law["offsets"]))
    period = run["plant_periods"].get(plant, run["control_period"])
    gains = [getattr(config, g) for g in GAINS]
    prediction = predict(a, b, *gains, turn_rate(config.leader), period)
    return {
        "topology": _graph_name(law),
        **dict(zip(GAINS, gains, strict=True)),
        "graph": (a, b),
        "predicted": bool(prediction["hurwitz"]),
        "sampled": bool(prediction["observer_sampled_stable"]),
    }


def _graph_name(law: dict) -> str:
    """The topology, with its weights and team size where they are not 1, 1 and 4: a sweep over
    them makes other graphs of one name."""
    extra = [f"{k} {law[k]:g}" for k in ("edge_weight", "pin_weight") if law[k] != 1.0]
    extra += [f"N {len(law['offsets'])}"] * (len(law["offsets"]) != 4)
    return f"{law['topology']} ({', '.join(extra)})" if extra else law["topology"]


def _num(value: float | None) -> float:
    """A metric as the journal keeps it (inf and NaN as null): NaN for null, for ``fmt``."""
    return math.nan if value is None else value


def _inf(value: float | None) -> float:
    """A row's settling time: the journal keeps inf (not within the run) as null."""
    return math.inf if value is None else value


def _median(values: list[float]) -> float:
    finite = [v for v in values if v is not None]
    return float(np.median(finite)) if finite else math.nan


def heat_maps(runs: list[dict], axes: tuple[str, str], path: Path) -> None:
    """Median settling time over ``axes`` (the other gains and the seeds pooled), one map per
    topology; grey: never settled in the run; x: the linearisation predicts instability."""
    from formation_mj.plots import plt  # matplotlib only when a report is drawn

    topologies = list(dict.fromkeys(r["topology"] for r in runs))
    xs = sorted({r[axes[0]] for r in runs})
    ys = sorted({r[axes[1]] for r in runs})
    cols = min(4, len(topologies))
    rows_ = math.ceil(len(topologies) / cols)
    fig, grid = plt.subplots(
        rows_, cols, figsize=(4.2 * cols, 4.0 * rows_ + 0.6), squeeze=False, layout="constrained"
    )
    fig.suptitle(
        f"median settling time [s] over ({axes[0]}, {axes[1]}), other gains and seeds pooled; "
        "grey: not settled within the run; red x: the linearisation predicts instability"
    )
    finite = [
        t for r in runs if r["metrics"] and (t := r["metrics"]["settling_s"]) is not None and t > 0
    ]  # a row keeps inf as null (the journal's JSON)
    vmin, vmax = (min(finite), max(finite)) if finite else (1.0, 10.0)
    image = None
    cells = defaultdict(list)  # (topology, x, y) -> its runs
    for r in runs:
        cells[r["topology"], r[axes[0]], r[axes[1]]].append(r)
    for ax, topology in zip(grid.ravel(), topologies, strict=False):
        cell = np.full((len(ys), len(xs)), np.nan)
        unstable = np.zeros_like(cell, dtype=bool)
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                here = cells.get((topology, x, y), [])
                times = [
                    _inf(r["metrics"]["settling_s"]) if r["metrics"] else math.inf for r in here
                ]
                cell[i, j] = np.median(times) if times else np.nan
                unstable[i, j] = any(not r["predicted"] for r in here)
        ax.set_facecolor("0.8")  # never settled (inf) is drawn as the background
        shown = np.where(np.isfinite(cell), cell, np.nan)
        image = ax.imshow(
            shown, origin="lower", cmap="viridis", norm=_log_norm(vmin, vmax), aspect="auto"
        )
        for i, j in zip(*np.nonzero(unstable), strict=True):
            ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=12)
        ax.set_xticks(range(len(xs)), [fmt(x) for x in xs])
        ax.set_yticks(range(len(ys)), [fmt(y) for y in ys])
        ax.set(title=topology, xlabel=axes[0], ylabel=axes[1])
    for ax in grid.ravel()[len(topologies) :]:
        ax.axis("off")
    if image is not None:
        fig.colorbar(image, ax=grid.ravel().tolist(), shrink=0.8, label="settling time [s]")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _log_norm(vmin: float, vmax: float):
    from matplotlib.colors import LogNorm

    return LogNorm(vmin=max(vmin, 1e-3), vmax=max(vmax, vmin * 1.01, 1e-3 * 1.01))


def report(rows: list[dict], record: dict, folder: Path) -> list[str]:
    """The characterisation's markdown section; draws ``characterisation.png`` into ``folder``
    when two gains vary."""
    runs = points(rows, record)
    by_topology = defaultdict(list)
    for r in runs:
        by_topology[r["topology"]].append(r)
    varying = [g for g in GAINS if len({r[g] for r in runs}) > 1]
    lines = [
        "## Seed 002 (reconstructed law): the gain characterisation",
        "",
        f"{len(runs)} runs over {len(by_topology)} graphs (topologies, with their weights and "
        f"team size where not 1, 1, 4); gains varied: "
        f"{', '.join(varying) or 'none'}. Settling time: the worst objective's first time "
        "within 2 % of its peak, for good. Stable (measured): the chained-form error's "
        "peak over the run's last quarter is below its peak over the second quarter (or it "
        "has reached 1e-9 of its start); a failed run is not. Predicted: every root of s^2 + k1 lambda s "
        "+ omega_0^2 (1 + k2 lambda) over eig(L + B) in the open left half-plane.",
        "",
    ]
    if len(varying) >= 2:
        axes = tuple(sorted(varying, key=lambda g: -len({r[g] for r in runs}))[:2])
        heat_maps(runs, axes, folder / "characterisation.png")
        lines += ["![settling-time maps](characterisation.png)", ""]
    # topology table
    lines += [
        "### Topologies: spectrum, prediction and measurement",
        "",
        "| topology | eig(L + B) | min Re | runs | failed | predicted stable | measured stable "
        "| agreement | median measured / predicted rate |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    total, agree = 0, 0
    confusion = defaultdict(int)
    for topology, group in by_topology.items():
        a, b = group[0]["graph"]
        lam = eigenvalues(laplacian(a) + np.diag(b))
        ok = [r for r in group if r["metrics"]]
        failed = len(group) - len(ok)
        predicted = sum(r["predicted"] for r in group)
        measured = sum(r["measured"] for r in group)
        agreeing = sum(r["predicted"] == r["measured"] for r in group)
        total += len(group)
        agree += agreeing
        for r in group:
            confusion[(r["predicted"], r["measured"])] += 1
            confusion["sampling"] += r["predicted"] and not r["sampled"]
        confusion["failed"] += failed
        ratios = [
            r["metrics"]["rate_ratio"]
            for r in ok
            if r["metrics"]["stable_measured"] and r["metrics"]["rate_ratio"] is not None
        ]
        eig = ", ".join(
            fmt(complex(round(x.real, 3), round(x.imag, 3)))
            if abs(x.imag) > 1e-9
            else fmt(round(float(x.real), 3))
            for x in lam
        )
        lines.append(
            f"| {topology} | {eig} | {fmt(float(lam.real.min()))} | {len(group)} | {failed} | "
            f"{predicted}/{len(group)} | {measured}/{len(group)} | {agreeing}/{len(group)} | "
            f"{fmt(_median(ratios))} |"
        )
    lines += [
        "",
        f"Prediction and measurement agree on stability in {agree} of {total} runs "
        f"({100 * agree / max(total, 1):.1f} %): predicted stable and converged "
        f"{confusion[(True, True)]}, predicted stable but not converged {confusion[(True, False)]}, "
        f"predicted unstable but converged {confusion[(False, True)]}, predicted unstable and not "
        f"converged {confusion[(False, False)]}; {confusion['failed']} runs failed (diverged: "
        "counted as not converged). The "
        "note's condition is for the continuous-time law; of the runs it calls stable, "
        f"{confusion['sampling']} have observers that the Euler step of the control period makes "
        "unstable (|1 - h k_zeta lambda| >= 1 for an eigenvalue of L + mu B).",
        "",
        "### Best gains per topology",
        "",
        "Among the converged runs: the smallest settling time, else the smallest error left.",
        "",
        "| topology | "
        + " | ".join(GAINS)
        + " | settling [s] | formation overshoot | final tracking error [m] "
        "| predicted / measured rate [1/s] |",
        "|---|" + "---|" * (len(GAINS) + 4),
    ]
    for topology, group in by_topology.items():
        good = [r for r in group if r["metrics"] and r["metrics"]["stable_measured"]]
        if not good:
            lines.append(
                f"| {topology} | " + " | ".join("-" for _ in GAINS) + " | no converged run | | | |"
            )
            continue

        def rank(r):  # settled first, soonest; then the smallest error left (null: inf)
            m = r["metrics"]
            return (_inf(m["settling_s"]), _inf(m["tracking_error_final_m"]))

        best = min(good, key=rank)
        m = best["metrics"]
        lines.append(
            f"| {topology} | "
            + " | ".join(fmt(best[g]) for g in GAINS)
            + f" | {fmt(_inf(m['settling_s']))} | {fmt(_num(m['formation_overshoot']))} | "
            f"{fmt(_num(m['tracking_error_final_m']))} | "
            f"{fmt(_num(m['rate_predicted']))} / {fmt(_num(m['rate_measured']))} |"
        )
    return [*lines, ""]
