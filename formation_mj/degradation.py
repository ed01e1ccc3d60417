"""Degradation curves: a sweep over one numeric axis (a fault's loss probability, a delay) as each
claim's pass rate and margin against that axis, and where each promise breaks.

A scenario's ``[degradation]`` table declares such a sweep as a study (:class:`Study`): ``bench``
runs it, and its report carries the curves with the ``formation-mj sweep`` command that makes the
same rows (its ``NAME-sweep.json`` is that sweep's ``sweep.json``).
"""

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from formation_mj.formatting import cell, fmt
from formation_mj.stats import clopper_pearson

if TYPE_CHECKING:
    from formation_mj.spec import ScenarioSpec
    from formation_mj.sweep import Job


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
    as failing every claim). Where every run raised, one curve, ``(every run)``, of errors."""
    points: dict[float, list[dict]] = {}
    for r in rows:
        value = next(float(o.partition("=")[2]) for o in r["overrides"] if o.startswith(key + "="))
        points.setdefault(value, []).append(r)
    xs = sorted(points)
    first = next((r for r in rows if r["claims"]), None)
    # where every run raised, one curve of them: each run fails it, as it fails every claim
    ids = [c["id"] for c in first["claims"]] if first else ["(every run)"]
    out = {}
    for claim in ids:
        rate, median, worst, errors, interval = [], [], [], [], []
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
            passed = sum(bool(c["passed"]) for c in judged)
            rate.append(passed / n if n else np.nan)
            interval.append(clopper_pearson(passed, n))
            median.append(np.median(margins) if margins.size else np.nan)
            worst.append(margins.min() if margins.size else np.nan)
            errors.append(failed)
        out[claim] = {
            "x": np.array(xs),
            "pass_rate": np.array(rate),
            "median": np.array(median),
            "worst": np.array(worst),
            "errors": np.array(errors),
            "interval": np.array(interval),  # (points, 2): the rate's 95 % Clopper-Pearson
        }
    return out


def break_point(curve: dict[str, np.ndarray], level: float) -> float:
    """The smallest grid value whose pass rate is below ``level`` (nan: never)."""
    below = curve["x"][curve["pass_rate"] < level]
    return float(below[0]) if below.size else float("nan")


def section(
    rows: list[dict],
    grid: list[str],
    folder: Path,
    png: str | None = "degradation.png",
    title: str = "",
    intro: tuple[str, ...] = (),
) -> list[str]:
    """The markdown of a one-axis sweep's degradation, with ``png`` drawn in ``folder`` (None:
    no figure); [] for any other grid. ``title`` replaces the heading, ``intro`` (lines) goes
    under it."""
    found = axis(grid)
    if found is None or not rows:
        return []
    key, _ = found
    by_claim = curves(rows, key)
    if png is not None:
        draw(by_claim, key, folder / png, title)
    lines = [
        f"## {title or f'Degradation against {key}'}",
        "",
        *intro,
        "Each claim's pass rate over the seeds of each point (a run that diverged fails every "
        "claim), its median and worst margin, and where it breaks: the first value at which "
        "some run fails it, and the first at which most do.",
        "",
        *([f"![degradation]({png})", ""] if png is not None else []),
        "A cell: pass rate [its 95 % Clopper-Pearson interval] (median / worst margin); n/a: no "
        "run judged it.",
        "",
        f"| {key} | " + " | ".join(by_claim) + " | errors |",
        "|---" * (len(by_claim) + 2) + "|",
    ]
    xs = next(iter(by_claim.values()))["x"] if by_claim else []
    for k, x in enumerate(xs):
        cells = [
            "n/a"
            if np.isnan(c["pass_rate"][k])
            else f"{fmt(c['pass_rate'][k])} [{c['interval'][k][0]:.2f}, {c['interval'][k][1]:.2f}]"
            f" ({fmt(c['median'][k])} / {fmt(c['worst'][k])})"
            for c in by_claim.values()
        ]
        errors = int(next(iter(by_claim.values()))["errors"][k])
        lines.append(f"| {fmt(x)} | " + " | ".join(cells) + f" | {errors} |")
    raised = [r for r in rows if r["error"]]
    if raised:
        first = raised[0]
        lines += ["", f"{len(raised)} of {len(rows)} runs raised (counted as failing every "
                  f"claim); the first, seed {first['seed']} at {' '.join(first['overrides'])}: "
                  f"{cell(first['error'])}"]  # fmt: skip
    lines += ["", f"| claim | first {key} with a failing run | first {key} failing most runs |",
              "|---|---|---|"]  # fmt: skip
    for claim, b in break_points(by_claim).items():
        if np.isnan(by_claim[claim]["pass_rate"]).all():
            lines.append(f"| {claim} | n/a (never judged) | n/a |")
            continue
        first, most = ("never" if v is None else fmt(v) for v in b.values())
        lines.append(f"| {claim} | {first} | {most} |")
    return [*lines, ""]


def draw(by_claim: dict[str, dict[str, np.ndarray]], key: str, path: Path, title: str = "") -> None:
    """One column per claim: the pass rate above, the median and worst margin below."""
    from formation_mj import plots

    plt = plots.plt
    n = max(1, len(by_claim))
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n + 1, 5.6), squeeze=False, sharex=True)
    fig.suptitle(f"{title.replace('`', '') or 'Degradation'} against {key}")
    for j, (claim, c) in enumerate(by_claim.items()):
        top, bottom = axes[0, j], axes[1, j]
        top.plot(c["x"], c["pass_rate"], "o-", color="C0")
        top.set_ylim(-0.05, 1.05)
        top.set_title(claim, fontsize=9)
        if np.isnan(c["pass_rate"]).all():
            top.text(0.5, 0.5, "never judged", ha="center", transform=top.transAxes)
        bottom.plot(c["x"], c["median"], "o-", color="C1", label="median")
        bottom.plot(c["x"], c["worst"], "s--", color="C3", label="worst")
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_xlabel(key, fontsize=8)
        if j == 0:
            top.set_ylabel("pass rate")
            bottom.set_ylabel("margin")
            bottom.legend(fontsize=7)
    plots.save(fig, path)


def break_points(by_claim: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, float | None]]:
    """Per claim, the first value with a failing run and the first failing most runs (None:
    never; a claim never judged has neither)."""
    out = {}
    for claim, c in by_claim.items():
        judged = not np.isnan(c["pass_rate"]).all()
        first, most = (break_point(c, level) for level in (1.0, 0.5))
        out[claim] = {
            "first_failing": None if not judged or np.isnan(first) else first,
            "most_failing": None if not judged or np.isnan(most) else most,
        }
    return out


@dataclass
class Study:
    """A scenario's declared degradation study: its sweep's jobs and plan, then its rows."""

    spec: "ScenarioSpec"
    duration: float | None
    jobs: "list[Job]"
    plan: dict
    rows: list[dict] | None = None
    wall_s: float = 0.0

    @classmethod
    def of(cls, s: "ScenarioSpec", duration: float | None = None) -> "Study":
        """The study of ``s`` (which has a ``[degradation]`` table), planned: every run known
        before any starts.

        Raises:
            ScenarioError: a bad ``--duration`` for its runs.
        """
        from formation_mj import sweep

        d = s.degradation  # its points were validated with it (spec.load)
        seeds = list(range(s.run.seed, s.run.seed + d.seeds))
        jobs, plan = sweep.plan(s.source, d.plant, seeds, (), [d.grid], duration)
        return cls(s, duration, jobs, plan)

    @property
    def command(self) -> str:
        """The ``formation-mj sweep`` command whose rows (and ``sweep.json``) are this study's."""
        s, d = self.spec, self.spec.degradation
        parts = ["formation-mj sweep", s.name, "--plant", d.plant, "--seeds", str(d.seeds)]
        parts += ["--seed-start", str(s.run.seed)] * bool(s.run.seed)
        parts += ["--grid", d.grid]
        parts += ["--duration", repr(self.duration)] * (self.duration is not None)
        return " ".join(parts)

    def run(self, workers: int, progress: Callable[[int, int], None] | None = None) -> None:
        """Every run of the study, on a pool of ``workers``."""
        from formation_mj import sweep

        start = time.perf_counter()
        self.rows = sweep.execute(self.jobs, workers, progress=progress)
        self.wall_s = time.perf_counter() - start

    def record(self) -> dict:
        """What ``formation-mj sweep --out`` writes as ``sweep.json`` for this study."""
        from formation_mj import sweep

        return sweep.record(self.spec.name, self.plan, self.rows)

    def section(self, folder: Path, figures: bool, workers: int) -> list[str]:
        """The report's section: the sweep, its curves and break points."""
        s, d = self.spec, self.spec.degradation
        png = f"{s.name}-degradation.png" if figures else None
        length = self.duration if self.duration is not None else s.run.duration
        intro = (
            f"{s.title}. The sweep: `{self.command}` ({len(self.jobs)} runs, {d.seeds} seeds "
            f"from {s.run.seed} at each of {len(d.values)} points, {fmt(length)} s each, on the "
            f"{d.plant} plant; {self.wall_s:.0f} s wall on {min(workers, len(self.jobs))} "
            f"processes). Its rows: `{s.name}-sweep.json`, what that command writes as "
            "`sweep.json` with `--out DIR`. A study measures: its failing runs are its result "
            "and do not fail the suite.",
            "",
        )
        return section(self.rows, [d.grid], folder, png, f"Degradation study `{s.name}`", intro)

    def summary(self) -> dict:
        """report.json's entry: the sweep, and each claim's curve and break points."""
        from formation_mj.evaluate import json_safe

        d = self.spec.degradation
        by_claim = curves(self.rows, d.key)
        return json_safe(
            {  # a claim never judged has NaN curves: null in JSON
                "scenario": self.spec.name,
                "command": self.command,
                "key": d.key,
                "plant": d.plant,
                "seeds": d.seeds,
                "runs": len(self.rows),
                "wall_time_s": self.wall_s,
                "curves": {k: {n: v.tolist() for n, v in c.items()} for k, c in by_claim.items()},
                "break_points": break_points(by_claim),
            }
        )
