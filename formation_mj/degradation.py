"""Degradation curves: a sweep over one numeric axis (a fault's loss probability, a delay) as each
claim's pass rate and margin against that axis, and where each promise breaks."""

from pathlib import Path

import numpy as np

from formation_mj.formatting import fmt


def axis(grid: list[str]) -> tuple[str, list[float]] | None:
    """The key and values of a one-axis numeric grid (``KEY=V1,V2,...``), else None."""
    if len(grid) != 1:
        return None
    key, _, values = grid[0].partition("=")
    try:
        return key.strip(), [float(v) for v in values.split(",")]
    except ValueError:
        return None


def curves(rows: list[dict], key: str) -> dict[str, dict[str, np.ndarray]]:
    """Per claim, over the grid values in increasing order: ``x``, ``pass_rate`` (of the runs
    that judged it), ``median`` and ``worst`` margin, and ``errors`` (runs that raised, counted
    as failing every claim)."""
    points: dict[float, list[dict]] = {}
    for r in rows:
        value = next(float(o.partition("=")[2]) for o in r["overrides"] if o.startswith(key + "="))
        points.setdefault(value, []).append(r)
    xs = sorted(points)
    first = next((r for r in rows if r["claims"]), None)
    out = {}
    for claim in [c["id"] for c in first["claims"]] if first else []:
        rate, median, worst, errors = [], [], [], []
        for x in xs:
            judged, failed = [], 0
            for r in points[x]:
                if r["error"]:
                    failed += 1
                    continue
                c = next(c for c in r["claims"] if c["id"] == claim)
                if c["passed"] is not None:
                    judged.append(c)
            margins = np.array([c["margin"] for c in judged if c["margin"] is not None], float)
            n = len(judged) + failed
            rate.append(sum(bool(c["passed"]) for c in judged) / n if n else np.nan)
            median.append(np.median(margins) if margins.size else np.nan)
            worst.append(margins.min() if margins.size else np.nan)
            errors.append(failed)
        out[claim] = {
            "x": np.array(xs),
            "pass_rate": np.array(rate),
            "median": np.array(median),
            "worst": np.array(worst),
            "errors": np.array(errors),
        }
    return out


def break_point(curve: dict[str, np.ndarray], level: float) -> float:
    """The smallest grid value whose pass rate is below ``level`` (nan: never)."""
    below = curve["x"][curve["pass_rate"] < level]
    return float(below[0]) if below.size else float("nan")


def section(rows: list[dict], grid: list[str], folder: Path) -> list[str]:
    """The markdown of a one-axis sweep's degradation, with ``degradation.png`` in ``folder``;
    [] for any other grid."""
    found = axis(grid)
    if found is None or not rows:
        return []
    key, _ = found
    by_claim = curves(rows, key)
    draw(by_claim, key, folder / "degradation.png")
    lines = [
        f"## Degradation against {key}",
        "",
        "Each claim's pass rate over the seeds of each point (a run that diverged fails every "
        "claim), its median and worst margin, and where it breaks: the first value at which "
        "some run fails it, and the first at which most do.",
        "",
        "![degradation](degradation.png)",
        "",
        f"| claim | {key} | pass rate | median margin | worst margin | errors |",
        "|---|---|---|---|---|---|",
    ]
    for claim, c in by_claim.items():
        for k, x in enumerate(c["x"]):
            lines.append(
                f"| {claim} | {fmt(x)} | {fmt(c['pass_rate'][k])} | {fmt(c['median'][k])} | "
                f"{fmt(c['worst'][k])} | {int(c['errors'][k])} |"
            )
    lines += ["", f"| claim | first {key} with a failing run | first {key} failing most runs |",
              "|---|---|---|"]  # fmt: skip
    for claim, c in by_claim.items():
        if np.isnan(c["pass_rate"]).all():
            lines.append(f"| {claim} | n/a (never judged) | n/a |")
            continue
        first, most = break_point(c, 1.0), break_point(c, 0.5)
        lines.append(
            f"| {claim} | {'never' if np.isnan(first) else fmt(first)} | "
            f"{'never' if np.isnan(most) else fmt(most)} |"
        )
    return [*lines, ""]


def draw(by_claim: dict[str, dict[str, np.ndarray]], key: str, path: Path) -> None:
    """One column per claim: the pass rate above, the median and worst margin below."""
    from formation_mj import plots

    plt = plots.plt
    n = max(1, len(by_claim))
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n + 1, 5.6), squeeze=False, sharex=True)
    fig.suptitle(f"Degradation against {key}")
    for j, (claim, c) in enumerate(by_claim.items()):
        top, bottom = axes[0, j], axes[1, j]
        top.plot(c["x"], c["pass_rate"], "o-", color="C0")
        top.set_ylim(-0.05, 1.05)
        top.set_title(claim, fontsize=9)
        bottom.plot(c["x"], c["median"], "o-", color="C1", label="median")
        bottom.plot(c["x"], c["worst"], "s--", color="C3", label="worst")
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_xlabel(key, fontsize=8)
        if j == 0:
            top.set_ylabel("pass rate")
            bottom.set_ylabel("margin")
            bottom.legend(fontsize=7)
    plots.save(fig, path)
