"""Many runs as one: R runs of one scene stepped together, one law call per control period.

A sweep's chunk, a bench scenario's trials and a single ``run`` (a batch of one) all run here for a
paper whose law is over a run axis (``PaperKind.batched``): each run's law is built and its robots
placed as on its own, the laws are joined (``stack``) and the plant holds every run (ideal plants
as arrays, MuJoCo through ``mujoco.batch.Batch``), and the generic sampled loop steps them all.
Every operation is elementwise or within one run, so each run's recording, counts and claims are
bit for bit those of the run on its own. A run that diverges leaves the batch as its error; the
others finish. A batch whose recording would not fit in memory is split in halves.
"""

import gc
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from formation_mj import runner
from formation_mj.errors import DivergenceError, FormationError, ScenarioError
from formation_mj.faults import Injector
from formation_mj.kinds import EachRun, Progress
from formation_mj.recording import Recording, RecordingSizeError, RunResult
from formation_mj.schema import ScenarioSpec


def key(spec: ScenarioSpec, plant: str, duration: float | None) -> tuple:
    """What runs of one batch share: the paper, the plant, the control period and length, the
    robot model and team size (MuJoCo's compiled scene), and a track's radius and sweep."""
    track = spec.robots.track
    sweep = None
    if track is not None:
        o = track.sonar
        sweep = (track.radius, track.body, o.spacing, o.positions, o.readings, o.rays, o.beam)
    return (
        spec.law.kind,
        plant,
        spec.run.period(plant),
        runner.control_steps(spec, plant, duration),
        spec.robots.model,
        spec.robots.n,
        sweep,
    )


def run(
    specs: list[ScenarioSpec],
    plant: str,
    seeds: list[int],
    duration: float | None = None,
    progress: Progress | None = None,
    baseline: bool = False,
    threads: int = 1,
    each: Callable[[int, "RunResult | FormationError"], Any] | None = None,
) -> list:
    """Run ``specs[r]`` with ``seeds[r]`` on ``plant``, all at once: each run's RunResult, or the
    error that stopped it (a DivergenceError naming its step, time and robot); with ``each``,
    ``each(r, that)`` instead, called as soon as the (part-)batch of run r has finished, so that
    its recordings need not outlive it (a sweep keeps a row, not the run).

    Args:
        specs, seeds: the runs (of one ``key``).
        duration: simulated time [s]; None: the files' ``run.duration``.
        progress: called with the completed fraction.
        baseline: time ``Batch.step`` alone on the runs' batch after the runs, from their last
            states (``raw_steps_per_s``: the batch's simulation-steps per second, what its
            runs' closed loop, ``physics_steps / wall_time_s``, is measured against).
        threads: the MuJoCo batch's threads.
        each: what to keep of each run (its index in ``specs``, its result or error).

    Raises:
        ScenarioError: a run's scenario does not fit its law or plant (as ``runner.run``).
        ValueError: the runs differ in ``key``, or their laws cannot be joined.
    """
    first = specs[0]
    for s in specs:
        if plant not in s.plants:
            raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
        if key(s, plant, duration) != key(first, plant, duration):
            raise ValueError(f"{s.name}: a batch needs one paper, period, length and team")
    try:
        results = _run(specs, plant, seeds, duration, progress, baseline, threads)
    except RecordingSizeError as exc:  # at the first row, before anything is allocated
        if len(specs) > 1:  # a batch too large: halves, each its own batch
            half = len(specs) // 2
            later = None if each is None else (lambda r, x: each(r + half, x))
            return [
                *run(specs[:half], plant, seeds[:half], duration, None, baseline, threads, each),
                *run(specs[half:], plant, seeds[half:], duration, progress, baseline, threads,
                     later),
            ]  # fmt: skip
        asked = duration
        length = first.run.duration if duration is None else duration
        where = (first.source, exc.key) if exc.key else runner._length_key(first, asked)
        raise ScenarioError(*where, f"{length:g} s is too long to record: {exc}") from None
    if each is None:
        return results
    kept = []
    while results:  # each run's recording let go of as soon as it is kept
        kept.append(each(len(kept), results.pop(0)))
    return kept


def _run(specs, plant, seeds, duration, progress, baseline, threads) -> list:
    first = specs[0]
    period = first.run.period(plant)
    steps = runner.control_steps(first, plant, duration)
    prepared = [runner.prepare(s, plant, seed) for s, seed in zip(specs, seeds, strict=True)]
    laws, states, rngs = zip(*prepared, strict=True)
    stack = getattr(type(laws[0]), "stack", None)  # a law of one run at a time: run by run
    law = stack(list(laws)) if stack is not None else EachRun(list(laws))
    sim = runner.build_plant(specs, plant, list(states), law.command, list(rngs), threads)
    injector = None
    if any(f.fault != "silent" for s in specs for f in s.faults.robots):
        injector = Injector([s.faults for s in specs], period, [g["faults"] for g in rngs])
    # a batch takes what one run may (half the machine) shared among as many batches as the
    # machine has cores (a sweep's workers), halved again for the judging of its runs
    budget = runner.memory_budget() // (1 if len(specs) == 1 else 2 * _cores())
    rec = Recording(t=np.arange(steps) * period, budget=budget, runs=len(specs))
    stopped: dict[int, DivergenceError] = {}
    start = time.perf_counter()
    collecting = gc.isenabled()
    gc.disable()  # the loop makes no cycles; Python's collector, woken by its dicts, costs more
    try:  # than the recording itself (measured: a third of a 250-run batch's loop)
        with np.errstate(all="ignore"):  # a NaN or an inf is caught by the divergence checks
            runner.sampled(law, sim, rec, progress, injector, stopped)
    finally:
        if collecting:
            gc.enable()
    runs = len(specs)
    wall = (time.perf_counter() - start) / runs
    raw = None
    if baseline and hasattr(sim, "raw_rate"):  # the batch's own bare stepping, as many steps
        raw = sim.raw_rate(max(1, min(sim.physics_steps, runner.BASELINE_STEPS // runs)))
    phases = {k: v / runs for k, v in rec.phases.items()}
    network = law.network
    if network is not None and "law" in phases:  # the law's messages, timed by the network
        phases["network"] = network.wall_s / runs
        phases["law"] -= phases["network"]
    counts = law.summaries()
    out: list[RunResult | FormationError] = []
    for r, (s, seed, lw) in enumerate(zip(specs, seeds, laws, strict=True)):
        if r in stopped:
            out.append(stopped[r])
            continue
        result = runner.result(s, plant, seed, rec.run(r, phases), wall, lw, sim, raw)
        result.counts = counts[r]
        out.append(result)
    if progress is not None:
        progress(1.0)
    return out


def _cores() -> int:
    """The cores this process may use (a sweep's default workers)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def group(items: list, key_of) -> list[list[int]]:
    """Indices of ``items`` grouped by ``key_of(item)``, each group in order, groups in the order
    of their first item."""
    groups: dict = {}
    for i, item in enumerate(items):
        groups.setdefault(key_of(item), []).append(i)
    return list(groups.values())
