"""The engine: R >= 1 runs of any paper, scenario -> plant -> law every control period, into a
columnar recording. ``run`` is a batch of one (``runs``); a sweep's chunk, a bench scenario's
trials, a fragility ensemble and a falsifier's generation are batches of more. It sits above the
plants and papers and below sweep, bench and the CLI: nothing it imports imports it back.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import dataclasses
import functools
import gc
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from formation_mj import plants
from formation_mj.catalog import SEED_STREAMS, in_order
from formation_mj.errors import ConfigError, DivergenceError, FormationError, ScenarioError
from formation_mj.faults import Injector
from formation_mj.kinds import EachRun, Law, Plant, Progress
from formation_mj.metrics import BETWEEN
from formation_mj.observations import columns
from formation_mj.recording import Recording, RecordingSizeError, RunResult
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec

# Most physics steps of a run's bare-mj_step baseline: a fifth of a second to about a second.
BASELINE_STEPS = 20_000


def seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators, one per named stream, from a single root seed."""
    children = np.random.SeedSequence(seed).spawn(len(SEED_STREAMS))
    return {name: np.random.default_rng(c) for name, c in zip(SEED_STREAMS, children, strict=True)}


def seed_draws(spec: ScenarioSpec) -> tuple[str, ...]:
    """The inputs a scenario's seed draws (names of ``SEED_STREAMS``): empty where every run of it
    is the same whatever the seed."""
    return in_order({*spec.robots.seed_draws, *spec.law.seed_draws, *spec.faults.seed_draws})


def memory_budget() -> int:
    """Bytes a run's recording may take: half of the machine's memory."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):  # not a POSIX system: no check
        return 2**62


def _length_key(spec: ScenarioSpec, duration: float | None) -> tuple[str, str]:
    """(source, key) that set a run's length: ``--duration`` when given, else the file's."""
    return ("--duration", "") if duration is not None else (spec.source, "run.duration")


def control_steps(spec: ScenarioSpec, plant: str, duration: float | None = None) -> int:
    """Number of control periods in ``duration`` [s] (None: the file's ``run.duration``) on
    ``plant``; refuses a run shorter than one period, or one whose clock alone (8 bytes a period)
    would not fit in memory. The one length check of ``run``, ``bench`` and ``sweep``.

    Raises:
        ScenarioError: naming ``--duration`` or the file's key.
    """
    period = spec.run.period(plant)
    length = spec.run.duration if duration is None else duration
    ratio = length / period
    if not math.isfinite(ratio) or ratio >= memory_budget() / 8:
        raise ScenarioError(
            spec.source,
            spec.run.period_key(plant),
            f"{length:g} s at {period:g} s per period is more periods than memory can record",
        )
    if ratio < 1 - 1e-9:
        raise ScenarioError(
            *_length_key(spec, duration),
            f"{length:g} s is shorter than one control period of {spec.name} ({period:g} s)",
        )
    return round(ratio)


def sampled(
    law: Law,
    plant: Plant,
    rec: Recording,
    progress: Progress | None,
    faults: Injector | None = None,
    stopped: dict[int, DivergenceError] | None = None,
) -> None:
    """The digital loop: observe, command, hold over one period, record; every control period.

    The one loop of every sampled run, whatever the number of runs it holds: a batched plant's
    arrays have the run axis first, and its ``advance`` returns the runs that diverged in the
    period, which go into ``stopped`` (the loop ends once every run has stopped); a plant of one
    run raises instead. Robot faults sit between the plant and the law: the law reads what a
    faulty sensor says and a stopped robot's plant gets zero; the recording keeps the true state
    and the applied command. The wall time of each phase is summed into ``rec.phases`` (five clock
    reads a period). A law whose period is compiled for the plant's motion (``law.motion`` is
    ``plant.motion``), where no robot fault sits between them and no message can be lost, late or
    cut, runs every period after the first in its own kernel (``law.periods``, :func:`_compiled`):
    ``compiled`` is then that time (law, network, plant and recording in one)."""
    steps = len(rec.t)
    tick = max(1, steps // 100)
    times = rec.t.tolist()  # Python floats: the law's t
    clock = time.perf_counter
    observe = decide = actuate = record = physics = compiled = 0.0
    runs = getattr(plant, "runs", 1)  # a plant of one run raises on divergence instead
    # a law whose period is compiled for this plant takes over after the first period (which
    # allocates the recording and primes the network as every period did)
    motion, network = getattr(law, "motion", None), getattr(law, "network", None)
    fast = None
    if (motion is not None and motion == getattr(plant, "motion", None) and faults is None
            and (network is None or network.clean)):  # fmt: skip
        fast = functools.partial(law.periods, plant)
    t0 = clock()
    k = 0
    while k < steps:
        obs = plant.observe()
        seen = obs if faults is None else faults.sense(times[k], obs)
        t1 = clock()
        try:
            command, signals = law.step(times[k], seen)
        except ArithmeticError as exc:  # Python float arithmetic (math, **) raises, numpy does not
            raise DivergenceError(
                f"the law's arithmetic failed at step {k}, t = {times[k]:.4f} s: {exc}"
            ) from None
        t2 = clock()
        if faults is not None:
            command = faults.command(times[k], command)
        ratio = plant.actuate(command)
        t3 = clock()
        if isinstance(command, np.ndarray):
            signals = {"commands": command, **signals}
        rec.write(k, {**columns(obs), "demand_ratio": ratio, **signals})
        t4 = clock()
        failed = plant.advance()
        t5 = clock()
        observe += t1 - t0
        decide += t2 - t1
        actuate += t3 - t2
        record += t4 - t3
        physics += t5 - t4
        t0 = t5
        k += 1
        if failed:
            stopped.update(failed)
            if len(stopped) == runs:
                break
        if fast is not None and k < steps:
            k = _compiled(fast, plant, rec, k, progress, stopped)
            compiled += clock() - t0
            t0 = clock()
        if progress is not None and k % tick == 0:
            progress(k / steps)
    if compiled:
        rec.phases["compiled"] = compiled
    rec.phases.update(
        observe=observe, law=decide, actuate=actuate, recording=record, physics=physics
    )


def _compiled(periods, plant: Plant, rec: Recording, first: int, progress: Progress | None,
              stopped: dict[int, DivergenceError]) -> int:  # fmt: skip
    """Periods first .. the end of a law's compiled loop on a kinematic plant, a hundredth of the
    run per call: ``periods(rec, k, last)`` steps periods k .. last - 1 of every run in one
    kernel, writing their rows, and says how many it stepped (fewer where a live run's state
    turned non-finite in the last of them); the plant's clock follows (``advanced``), and a run
    that stopped stops as in the sampled loop. Returns the next period."""
    steps = len(rec.t)
    chunk = max(1, steps // 100)
    k = first
    while k < steps:
        last = min(steps, k + chunk)
        rec.columns["demand_ratio"][:, k:last] = plant.ratios[:, None]  # no motor limits
        done = periods(rec, k, last)
        k += done
        if failed := plant.advanced(done):
            stopped.update(failed)
            if len(stopped) == plant.runs:
                return k
        if progress is not None:
            progress(k / steps)
    return steps


class OneRun:
    """A batched plant holding one run, as a law of one run sees it (the papers whose laws are
    not over a run axis yet): the run axis dropped from what it observes, added to what it is
    sent, and a divergence raised."""

    def __init__(self, sim) -> None:
        self.sim = sim

    def __getattr__(self, attr: str):
        return getattr(self.sim, attr)

    def observe(self):
        obs = self.sim.observe()
        rows = {k: v[0] for k, v in vars(obs).items() if isinstance(v, np.ndarray)}
        return dataclasses.replace(obs, **rows)

    def actuate(self, command: np.ndarray) -> np.ndarray:
        return self.sim.actuate(np.asarray(command)[None])[0]

    def advance(self) -> None:
        if failed := self.sim.advance():
            raise failed[0]


def prepare(spec: ScenarioSpec, plant: str, seed: int) -> tuple[Law, np.ndarray, dict]:
    """The law of one run (a batch of one, where its paper's law is batched), its robots'
    initial state, in the law's order, with the run's message faults configured, and its seed
    tree (``seed_streams``).

    Raises:
        ScenarioError: the robots or periods do not fit the law or the plant.
    """
    paper = PAPERS[spec.law.kind]
    team = plants.team(paper.team)
    period = spec.run.period(plant)
    rngs = seed_streams(seed)
    try:
        state = team.initial_state(spec.robots, rngs)
        robots = getattr(team, "at_start", lambda r, _: r)(spec.robots, state)  # as drawn
        law = paper.build(spec.law, robots, period, rngs["network"])
        state = paper.arrange(spec.law, spec.robots, state, rngs["initial_poses"])
    except ConfigError as exc:
        raise ScenarioError(spec.source, exc.key, exc.message) from None
    if spec.faults.communication:  # message faults are the communication layer's
        network = law.network
        if network is None:
            raise ScenarioError(
                spec.source, "faults", f"law kind {spec.law.kind!r} sends no messages to lose"
            )
        network.configure(spec.faults, period)
    return law, state, rngs


def build_plant(specs: list[ScenarioSpec], plant: str, states: list, command: str,
                rngs: list[dict], threads: int = 1) -> Plant:  # fmt: skip
    """The plant of the runs ``specs`` (one, where its team is not batched), their robots at
    ``states``, with their seed trees ``rngs`` (a plant's own noise).

    Raises:
        ScenarioError: the robots or periods do not fit the plant.
    """
    first = specs[0]
    team = plants.team(PAPERS[first.law.kind].team)
    period, key = first.run.period(plant), first.run.period_key(plant)
    # a task (whose costs include the closest approach between samples) or a claim on a series
    # judged between samples (``metrics.BETWEEN``) asks MuJoCo's wheeled robots for every
    # physics step's poses
    between = first.task is not None or any(c.signal.endswith(BETWEEN) for c in first.claims)
    traced = {"trace": True} if between else {}
    try:
        if getattr(team, "BATCHED", False):
            return team.build([s.robots for s in specs], plant, period, key, states, command,
                              rngs, threads, **traced)  # fmt: skip
        (state,), (own,) = states, rngs
        return team.build(first.robots, plant, period, key, state, command, own)
    except ConfigError as exc:
        raise ScenarioError(first.source, exc.key, exc.message) from None


def _together(spec: ScenarioSpec, plant: str) -> bool:
    """Whether runs of ``spec`` on ``plant`` step together, one plant holding them all: its team's
    plants hold R runs and its paper has no loop of its own there (a law not over a run axis then
    steps run by run within the period, ``kinds.EachRun``). Else each run of a batch runs through
    its paper's own loop in turn (seed 004's compiled periods)."""
    paper = PAPERS[spec.law.kind]
    batched_team = getattr(plants.team(paper.team), "BATCHED", False)
    return batched_team and paper.loop(spec.law, plant) is None


def setup(spec: ScenarioSpec, plant: str, seed: int) -> tuple[Law, Plant]:
    """The law and the plant of one run, the robots at their initial state, as a law of one run
    sees them.

    Raises:
        ScenarioError: the robots or periods do not fit the law or the plant.
    """
    law, state, rngs = prepare(spec, plant, seed)
    sim = build_plant([spec], plant, [state], law.command, [rngs])
    if getattr(plants.team(PAPERS[spec.law.kind].team), "BATCHED", False):
        sim = OneRun(sim)
    return law, sim


def run(
    spec: ScenarioSpec,
    plant: str = "mujoco",
    seed: int | None = None,
    duration: float | None = None,
    progress: Progress | None = None,
    baseline: bool = False,
) -> RunResult:
    """Run a scenario on one plant: a batch of one (``runs``).

    Args:
        spec: validated scenario.
        plant: ``ideal`` or ``mujoco``.
        seed: root seed; defaults to ``spec.run.seed``.
        duration: simulated time [s]; defaults to ``spec.run.duration``.
        progress: called with the completed fraction, about a hundred times per run.
        baseline: also time bare ``mj_step`` on the MuJoCo plant's model after a sampled run, for
            as many steps as the run took (at most BASELINE_STEPS): ``raw_steps_per_s``.

    Raises:
        ScenarioError: the plant is not offered by the scenario, or the periods do not fit.
        DivergenceError: MuJoCo warned or the state became non-finite.
    """
    seed = spec.run.seed if seed is None else seed
    (outcome,) = runs([spec], plant, [seed], duration, progress, baseline)
    if isinstance(outcome, Exception):
        raise outcome
    return outcome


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
        control_steps(spec, plant, duration),
        spec.robots.model,
        spec.robots.n,
        sweep,
    )


def group(items: list, key_of) -> list[list[int]]:
    """Indices of ``items`` grouped by ``key_of(item)``, each group in order, groups in the order
    of their first item."""
    groups: dict = {}
    for i, item in enumerate(items):
        groups.setdefault(key_of(item), []).append(i)
    return list(groups.values())


def runs(
    specs: list[ScenarioSpec],
    plant: str,
    seeds: list[int],
    duration: float | None = None,
    progress: Progress | None = None,
    baseline: bool = False,
    threads: int = 1,
    each: Callable[[int, "RunResult | FormationError"], Any] | None = None,
) -> list:
    """Run ``specs[r]`` with ``seeds[r]`` on ``plant``, as one batch: each run's RunResult, or the
    error that stopped it (a DivergenceError naming its step, time and robot); with ``each``,
    ``each(r, that)`` instead, called as soon as the (part-)batch of run r has finished, so that
    its recordings need not outlive it (a sweep keeps a row, not the run).

    The one engine of every run: R runs of a paper whose team's plants hold R runs step together
    (``_together``), one law call per period over all of them, each run bit for bit the run on its
    own (every operation is elementwise or within one run); a run that diverges leaves the batch
    as its error, the others finish, and a batch whose recording would not fit in memory is split
    in halves. The runs of a paper with a loop of its own (seed 004) run through it in turn.

    Args:
        specs, seeds: the runs (of one ``key``).
        duration: simulated time [s]; None: the files' ``run.duration``.
        progress: called with the completed fraction.
        baseline: time the bare physics after the runs, from their last states
            (``raw_steps_per_s``: what their closed loop, ``physics_steps / wall_time_s``, is
            measured against).
        threads: the MuJoCo batch's threads.
        each: what to keep of each run (its index in ``specs``, its result or error).

    Raises:
        ScenarioError: a run's scenario does not fit its law or plant.
        ValueError: the runs differ in ``key``, or their laws cannot be joined.
    """
    first = specs[0]
    for s in specs:
        if plant not in s.plants:
            raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
        if key(s, plant, duration) != key(first, plant, duration):
            raise ValueError(f"{s.name}: a batch needs one paper, period, length and team")
    if not _together(first, plant):
        return _in_turn(specs, plant, seeds, duration, progress, baseline, each)
    try:
        results = _batch(specs, plant, seeds, duration, progress, baseline, threads)
    except RecordingSizeError as exc:  # at the first row, before anything is allocated
        if len(specs) > 1:  # a batch too large: halves, each its own batch
            half = len(specs) // 2
            later = None if each is None else (lambda r, x: each(r + half, x))
            return [
                *runs(specs[:half], plant, seeds[:half], duration, None, baseline, threads, each),
                *runs(specs[half:], plant, seeds[half:], duration, progress, baseline, threads,
                      later),
            ]  # fmt: skip
        length = first.run.duration if duration is None else duration
        where = (first.source, exc.key) if exc.key else _length_key(first, duration)
        raise ScenarioError(*where, f"{length:g} s is too long to record: {exc}") from None
    if each is None:
        return results
    kept = []
    while results:  # each run's recording let go of as soon as it is kept
        kept.append(each(len(kept), results.pop(0)))
    return kept


def _in_turn(specs, plant, seeds, duration, progress, baseline, each) -> list:
    """The runs of a batch one after another, each through its paper's own loop (or the sampled
    loop on a plant of one run): a run that diverges is its error, as in a batch."""
    out = []
    for r, (s, seed) in enumerate(zip(specs, seeds, strict=True)):
        ticks = None if progress is None else functools.partial(_share, progress, r, len(specs))
        try:
            outcome = _alone(s, plant, seed, duration, ticks, baseline)
        except DivergenceError as exc:
            outcome = exc
        out.append(outcome if each is None else each(r, outcome))
    return out


def _share(progress: Progress, r: int, runs: int, fraction: float) -> None:
    """Run r's ``fraction`` as the batch's: runs one after another, each a 1/runs share."""
    progress((r + fraction) / runs)


def _alone(spec: ScenarioSpec, plant: str, seed: int, duration: float | None,
           progress: Progress | None, baseline: bool) -> RunResult:  # fmt: skip
    """One run on a plant of one run: its paper's own loop, or the generic sampled one."""
    steps = control_steps(spec, plant, duration)
    asked, duration = duration, spec.run.duration if duration is None else duration
    period = spec.run.period(plant)
    law, sim = setup(spec, plant, seed)
    rec = Recording(t=np.arange(steps) * period, budget=memory_budget())
    own = PAPERS[spec.law.kind].loop(spec.law, plant)
    injector = None
    if any(f.fault != "silent" for f in spec.faults.robots):
        if own is not None:
            raise ScenarioError(spec.source, "faults.robots", "this law runs its own loop")
        injector = Injector([spec.faults], period, [seed_streams(seed)["faults"]])
    loop = own or functools.partial(sampled, faults=injector)
    start = time.perf_counter()
    try:
        with np.errstate(all="ignore"):  # a NaN or an inf is caught by the divergence checks
            loop(law, sim, rec, progress)
    except RecordingSizeError as exc:  # raised at the first row, before anything is allocated
        where = (spec.source, exc.key) if exc.key else _length_key(spec, asked)
        raise ScenarioError(*where, f"{duration:g} s is too long to record: {exc}") from None
    wall = time.perf_counter() - start
    raw = None
    if baseline and own is None and hasattr(sim, "raw_rate"):
        raw = sim.raw_rate(min(sim.physics_steps, BASELINE_STEPS))
    network = law.network
    if network is not None and "law" in rec.phases:  # the law's messages, timed by the network
        rec.phases["network"] = network.wall_s
        rec.phases["law"] -= network.wall_s
    if progress is not None:
        progress(1.0)
    return result(spec, plant, seed, rec, wall, law, sim, raw)


def _batch(specs, plant, seeds, duration, progress, baseline, threads) -> list:
    """R runs stepped together: each run's law built and its robots placed as on its own, the
    laws joined (``stack``), the plant holding every run (ideal plants as arrays, MuJoCo through
    ``mujoco.batch.Batch``), the generic sampled loop stepping them all."""
    first = specs[0]
    period = first.run.period(plant)
    steps = control_steps(first, plant, duration)
    prepared = [prepare(s, plant, seed) for s, seed in zip(specs, seeds, strict=True)]
    laws, states, rngs = zip(*prepared, strict=True)
    stack = getattr(type(laws[0]), "stack", None)  # a law of one run at a time: run by run
    law = stack(list(laws)) if stack is not None else EachRun(list(laws))
    sim = build_plant(specs, plant, list(states), law.command, list(rngs), threads)
    injector = None
    if any(f.fault != "silent" for s in specs for f in s.faults.robots):
        injector = Injector([s.faults for s in specs], period, [g["faults"] for g in rngs])
    # a batch takes what one run may (half the machine) shared among as many batches as the
    # machine has cores (a sweep's workers), halved again for the judging of its runs
    budget = memory_budget() // (1 if len(specs) == 1 else 2 * _cores())
    rec = Recording(t=np.arange(steps) * period, budget=budget, runs=len(specs))
    stopped: dict[int, DivergenceError] = {}
    start = time.perf_counter()
    collecting = gc.isenabled()
    gc.disable()  # the loop makes no cycles; Python's collector, woken by its dicts, costs more
    try:  # than the recording itself (measured: a third of a 250-run batch's loop)
        with np.errstate(all="ignore"):  # a NaN or an inf is caught by the divergence checks
            sampled(law, sim, rec, progress, injector, stopped)
    finally:
        if collecting:
            gc.enable()
    count = len(specs)
    wall = (time.perf_counter() - start) / count
    raw = None
    if baseline and hasattr(sim, "raw_rate"):  # the batch's own bare stepping, as many steps
        raw = sim.raw_rate(max(1, min(sim.physics_steps, BASELINE_STEPS // count)))
    phases = {k: v / count for k, v in rec.phases.items()}
    network = law.network
    if network is not None and "law" in phases:  # the law's messages, timed by the network
        phases["network"] = network.wall_s / count
        phases["law"] -= phases["network"]
    counts = law.summaries()
    out: list[RunResult | FormationError] = []
    for r, (s, seed, lw) in enumerate(zip(specs, seeds, laws, strict=True)):
        if r in stopped:
            out.append(stopped[r])
            continue
        outcome = result(s, plant, seed, rec.run(r, phases), wall, lw, sim, raw)
        outcome.counts = counts[r]
        out.append(outcome)
    if progress is not None:
        progress(1.0)
    return out


def _cores() -> int:
    """The cores this process may use (a sweep's default workers)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def result(spec: ScenarioSpec, plant: str, seed: int, rec: Recording, wall: float, law: Law,
           sim: Plant, raw: float | None = None) -> RunResult:  # fmt: skip
    """The RunResult of a finished run: its recording and wall time [s], and what its law and
    plant say of themselves (a batch of runs passes each run's law and the shared plant)."""
    period = spec.run.period(plant)
    return RunResult(
        spec=spec,
        plant=plant,
        seed=seed,
        period=period,
        recording=rec,
        wall_time_s=wall,
        raw_steps_per_s=raw,
        physics_steps=sim.physics_steps,
        sim_time_s=len(rec.t) * period,
        timestep=sim.timestep,
        constants=dict(law.constants),
        counts=law.summary(),
        max_acceleration=sim.max_acceleration,
        max_speed=sim.max_speed,
        limited=sim.limited,
        disturbances=sim.disturbances,
        seed_draws=seed_draws(spec),
    )
