"""Monte Carlo: a scenario over many seeds (and a grid of overrides), on a local process pool.

Each run is independent and seeded from its own root seed, so a sweep's rows are the same whatever
the number of workers, and whatever the order in which they finish. Only claims and scalar metrics
travel back from the workers. A run that diverges or raises is a row with its error; the sweep goes
on. With a journal, every finished row is on disk as soon as it arrives, so an interrupted sweep
resumes with nothing lost and nothing run twice.
"""

import itertools
import json
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from formation_mj import outputs
from formation_mj import spec as spec_mod
from formation_mj.errors import FormationError, ScenarioError
from formation_mj.evaluate import check_names, json_safe, judge
from formation_mj.runner import control_steps, run

PLAN = "plan.json"  # what the sweep runs: resuming needs the same plan
JOURNAL = "runs.jsonl"  # one finished row per line, in the order they finished


@dataclass(frozen=True)
class Job:
    """One run of a sweep: its place in the sweep's order, and what it runs."""

    index: int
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
        if not sep or not key.strip() or not values.strip():
            raise ScenarioError("--grid", text, "expected KEY=V1,V2,...")
        axes.append([f"{key}={v}" for v in values.split(",")])
    return [tuple(p) for p in itertools.product(*axes)] if axes else [()]


def _one(job: Job) -> dict:
    """One row: the run's claims and metrics, or its error (a row of a sweep is never lost)."""
    row = {"job": job.index, "seed": job.seed, "overrides": list(job.overrides)}
    try:
        s = spec_mod.load(job.scenario, job.overrides)
        outcome = judge(run(s, job.plant, seed=job.seed, duration=job.duration))
    except Exception as exc:  # a diverging or failing run is a result of the sweep, not its end
        kind = "" if isinstance(exc, FormationError) else f"{type(exc).__name__}: "
        return {**row, "error": f"{kind}{exc}", "claims": [], "metrics": {}}
    return {
        **row,
        "error": None,
        "wall_time_s": outcome.result.wall_time_s,
        "claims": [c.as_dict() for c in outcome.claims],
        "metrics": outcome.metrics,
    }


def _quiet_worker() -> None:
    """Ctrl-C reaches the whole process group: the parent alone handles it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def plan(
    scenario: str,
    plant: str,
    seeds: list[int],
    overrides: tuple[str, ...] = (),
    grid: list[str] | None = None,
    duration: float | None = None,
) -> tuple[list[Job], dict]:
    """Every (grid point, seed) job, and the plan a journal must match to be resumed.

    Raises:
        ScenarioError: a bad scenario, override or grid, found before any run starts.
    """
    points = grid_points(grid or [])
    specs = []
    for point in points:  # validate every grid point up front: nothing runs on bad input
        s = spec_mod.load(scenario, (*overrides, *point))
        check_names(s)
        if plant not in s.plants:
            raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
        control_steps(s, plant, duration)
        specs.append(spec_mod.to_dict(s))
    jobs = [
        Job(k, scenario, (*overrides, *p), plant, seed, duration)
        for k, (p, seed) in enumerate(itertools.product(points, seeds))
    ]
    record = {
        "plant": plant,
        "seeds": seeds,
        "overrides": list(overrides),
        "grid": list(grid or []),
        "duration": duration,
        "specs": specs,  # the scenario as each grid point runs it: a changed file is another plan
    }
    return jobs, json_safe(record)


class Journal:
    """Rows on disk as they finish: ``plan.json`` and ``runs.jsonl`` in a work folder."""

    def __init__(self, folder: Path, record: dict, resume: bool) -> None:
        self.folder = folder
        plan_file, journal = folder / PLAN, folder / JOURNAL
        if plan_file.exists():
            if not resume:
                raise FormationError(
                    f"--out: an interrupted sweep is kept in {folder}: add --resume to finish it, "
                    "or remove that folder"
                )
            if json.loads(plan_file.read_text(encoding="utf-8")) != record:
                raise FormationError(
                    f"--resume: the sweep kept in {folder} ran another plan (scenario, seeds, grid, "
                    "overrides, duration or plant differ)"
                )
        elif resume:
            raise FormationError(f"--resume: no interrupted sweep is kept in {folder}")
        else:
            folder.mkdir(parents=True)
            outputs.mark(folder)  # ours from the start: a later sweep may resume it, or replace it
            plan_file.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
            journal.touch()
            outputs.mark(folder)
        self.rows = {}
        if journal.exists():
            text = journal.read_text(encoding="utf-8")
            if text and not text.endswith("\n"):  # a line cut by a hard kill: drop it, redo its run
                text = text[: text.rfind("\n") + 1]
                journal.write_text(text, encoding="utf-8")
            for line in text.splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a hard kill: that run is redone
                    continue
                self.rows[row["job"]] = row
        self._file = journal.open("a", encoding="utf-8")

    def add(self, row: dict) -> None:
        """Append a finished row and flush it to disk."""
        self.rows[row["job"]] = row
        self._file.write(json.dumps(json_safe(row)) + "\n")
        self._file.flush()

    def close(self) -> None:
        """Close the journal file."""
        self._file.close()


def execute(
    jobs: list[Job],
    workers: int,
    done: dict[int, dict] | None = None,
    on_row: Callable[[dict], None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[dict]:
    """Run the jobs not in ``done``; returns every row in job order.

    ``on_row`` sees each new row as it finishes. On Ctrl-C the workers are stopped and the
    KeyboardInterrupt goes on up; every row that had finished has been given to ``on_row``.
    """
    rows = dict(done or {})
    todo = [j for j in jobs if j.index not in rows]

    def take(row: dict) -> None:
        row = json.loads(json.dumps(json_safe(row)))  # as the journal keeps it: inf, NaN -> null
        rows[row["job"]] = row
        if on_row is not None:
            on_row(row)
        if progress is not None:
            progress(len(rows) / len(jobs))

    for row in parallel(_one, todo, workers, ordered=False):
        take(row)
    return [rows[j.index] for j in jobs]


def parallel(fn: Callable, items: list, workers: int, ordered: bool = True) -> Iterator:
    """``fn`` over ``items`` on a spawned process pool (in this process for one worker or item),
    each result as soon as it is done (``ordered``: in the items' order).

    The workers ignore Ctrl-C; the parent's KeyboardInterrupt stops them all before it goes up.
    """
    if workers <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    # Workers are born ignoring Ctrl-C (an ignored signal stays ignored across exec, and Python
    # then installs no KeyboardInterrupt handler), so that a worker still importing cannot print
    # a traceback; the initializer keeps it so for workers the pool starts later.
    main = threading.current_thread() is threading.main_thread()  # signals are the main thread's
    parent = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        pool = multiprocessing.get_context("spawn").Pool(min(workers, len(items)), _quiet_worker)
    finally:
        if main:
            signal.signal(signal.SIGINT, parent)
    try:
        yield from (pool.imap if ordered else pool.imap_unordered)(fn, items)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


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
    """Run every (grid point, seed) pair, without a journal; returns one row per run, in job order.

    Raises:
        ScenarioError: a bad scenario, override or grid, found before any run starts.
    """
    jobs, _ = plan(scenario, plant, seeds, overrides, grid, duration)
    return execute(jobs, workers, progress=progress)


def summarize(rows: list[dict]) -> list[dict]:
    """Per grid point and claim: pass rate, the worst run (smallest margin) with its seed, and the
    runs that ended in an error (they have no claims)."""
    out = []
    for point, group in itertools.groupby(rows, key=lambda r: tuple(r["overrides"])):
        group = list(group)
        errors = [r for r in group if r.get("error")]
        judged = [r for r in group if not r.get("error")]
        if not judged:
            out.append(
                {
                    "overrides": list(point),
                    "claim": None,
                    "passed": 0,
                    "runs": 0,
                    "errors": len(errors),
                    "worst_margin": None,
                    "worst_measured": None,
                    "bound": None,
                    "worst_seed": None,
                    "first_error": errors[0]["error"],
                    "first_error_seed": errors[0]["seed"],
                }
            )
            continue
        for k, first in enumerate(judged[0]["claims"]):
            results = [(r["claims"][k], r["seed"]) for r in judged]
            checked = [(c, seed) for c, seed in results if c["passed"] is not None]
            # a null margin (not finite) is the worst: nothing says how far it is from its bound
            worst = min(checked, key=_margin, default=(None, None))
            out.append(
                {
                    "overrides": list(point),
                    "claim": first["id"],
                    "passed": sum(bool(c["passed"]) for c, _ in checked),
                    "runs": len(checked),
                    "errors": len(errors),
                    "worst_margin": worst[0]["margin"] if worst[0] else None,
                    "worst_measured": worst[0]["measured"] if worst[0] else None,
                    "bound": worst[0]["bound"] if worst[0] else None,
                    "worst_seed": worst[1],
                    "first_error": errors[0]["error"] if errors else None,
                    "first_error_seed": errors[0]["seed"] if errors else None,
                }
            )
    return out


def _margin(claim_seed: tuple[dict, int]) -> tuple[bool, float]:
    margin = claim_seed[0]["margin"]
    return (margin is not None, margin if margin is not None else 0.0)


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
