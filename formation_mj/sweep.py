"""Monte Carlo: a scenario over many seeds (and a grid of overrides), on a local process pool.

Each run is independent and seeded from its own root seed, so a sweep's rows are the same whatever
the number of workers. Only claims and scalar metrics travel back from the workers.
"""

import itertools
import multiprocessing
import os
from collections.abc import Callable
from dataclasses import dataclass

from formation_mj import spec as spec_mod
from formation_mj.errors import ScenarioError
from formation_mj.evaluate import check_names, judge
from formation_mj.runner import run


@dataclass(frozen=True)
class Job:
    """One run of a sweep."""

    scenario: str
    overrides: tuple[str, ...]
    plant: str
    seed: int
    duration: float | None


def grid_points(grid: list[str]) -> list[tuple[str, ...]]:
    """``KEY=V1,V2`` strings -> every combination of ``KEY=Vi`` overrides (one empty point if none)."""
    axes = []
    for text in grid:
        key, sep, values = text.partition("=")
        if not sep or not key or not values:
            raise ScenarioError("--grid", text, "expected KEY=V1,V2,...")
        axes.append([f"{key}={v}" for v in values.split(",")])
    return [tuple(p) for p in itertools.product(*axes)] if axes else [()]


def _one(job: Job) -> dict:
    s = spec_mod.load(job.scenario, job.overrides)
    outcome = judge(run(s, job.plant, seed=job.seed, duration=job.duration))
    return {
        "seed": job.seed,
        "overrides": list(job.overrides),
        "wall_time_s": outcome.result.wall_time_s,
        "claims": [c.as_dict() for c in outcome.claims],
        "metrics": outcome.metrics,
    }


def sweep(
    scenario: str,
    plant: str,
    seeds: list[int],
    workers: int,
    overrides: tuple[str, ...] = (),
    grid: list[str] | None = None,
    duration: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[dict]:
    """Run every (grid point, seed) pair; returns one row per run, in job order.

    Raises:
        ScenarioError: a bad scenario, override or grid, found before any run starts.
    """
    points = grid_points(grid or [])
    for point in points:  # validate every grid point up front: nothing runs on bad input
        s = spec_mod.load(scenario, (*overrides, *point))
        check_names(s)
        if plant not in s.plants:
            raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
    jobs = [
        Job(scenario, (*overrides, *p), plant, seed, duration) for p in points for seed in seeds
    ]
    rows: list[dict] = []
    if workers <= 1:
        for job in jobs:
            rows.append(_one(job))
            if progress:
                progress(len(rows) / len(jobs))
        return rows
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        for row in pool.imap(_one, jobs):
            rows.append(row)
            if progress:
                progress(len(rows) / len(jobs))
    return rows


def summarize(rows: list[dict]) -> list[dict]:
    """Per grid point and claim: pass rate, and the worst run (smallest margin) with its seed."""
    out = []
    for point, group in itertools.groupby(rows, key=lambda r: tuple(r["overrides"])):
        group = list(group)
        for k, first in enumerate(group[0]["claims"]):
            results = [(r["claims"][k], r["seed"]) for r in group]
            checked = [(c, seed) for c, seed in results if c["passed"] is not None]
            worst = min(checked, key=lambda cs: cs[0]["margin"], default=(None, None))
            out.append(
                {
                    "overrides": list(point),
                    "claim": first["id"],
                    "passed": sum(bool(c["passed"]) for c, _ in checked),
                    "runs": len(checked),
                    "worst_margin": worst[0]["margin"] if worst[0] else None,
                    "worst_measured": worst[0]["measured"] if worst[0] else None,
                    "bound": worst[0]["bound"] if worst[0] else None,
                    "worst_seed": worst[1],
                }
            )
    return out


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
