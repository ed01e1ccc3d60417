"""One run: scenario -> plant -> law, every control period, into a columnar recording.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import functools
import math
import os
import time

import numpy as np

from formation_mj import plants
from formation_mj.catalog import SEED_STREAMS, in_order
from formation_mj.errors import ConfigError, DivergenceError, ScenarioError
from formation_mj.faults import Injector
from formation_mj.kinds import Law, Plant, Progress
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
) -> None:
    """The digital loop: observe, command, hold over one period, record; every control period.

    Robot faults sit between the plant and the law: the law reads what a faulty sensor says and a
    stopped robot's plant gets zero; the recording keeps the true state and the applied command.
    The wall time of each phase is summed into ``rec.phases`` (five clock reads a period)."""
    steps = len(rec.t)
    tick = max(1, steps // 100)
    times = rec.t.tolist()  # Python floats: the law's t
    clock = time.perf_counter
    observe = decide = actuate = record = physics = 0.0
    t0 = clock()
    for k in range(steps):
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
        plant.advance()
        t5 = clock()
        observe += t1 - t0
        decide += t2 - t1
        actuate += t3 - t2
        record += t4 - t3
        physics += t5 - t4
        t0 = t5
        if progress is not None and k % tick == 0:
            progress(k / steps)
    rec.phases.update(
        observe=observe, law=decide, actuate=actuate, recording=record, physics=physics
    )


def setup(spec: ScenarioSpec, plant: str, seed: int) -> tuple[Law, Plant]:
    """The law and the plant of one run, the robots at their initial state.

    Raises:
        ScenarioError: the robots or periods do not fit the law or the plant.
    """
    paper = PAPERS[spec.law.kind]
    team = plants.team(paper.team)
    period = spec.run.period(plant)
    rngs = seed_streams(seed)
    try:
        law = paper.build(spec.law, spec.robots, period, rngs["network"])
        state = team.initial_state(spec.robots, rngs)
        state = paper.arrange(spec.law, spec.robots, state, rngs["initial_poses"])
        sim = team.build(
            spec.robots, plant, period, spec.run.period_key(plant), state, law.command, rngs
        )
    except ConfigError as exc:
        raise ScenarioError(spec.source, exc.key, exc.message) from None
    if spec.faults.communication:  # message faults are the communication layer's
        network = law.network
        if network is None:
            raise ScenarioError(
                spec.source, "faults", f"law kind {spec.law.kind!r} sends no messages to lose"
            )
        network.configure(spec.faults, period)
    return law, sim


def run(
    spec: ScenarioSpec,
    plant: str = "mujoco",
    seed: int | None = None,
    duration: float | None = None,
    progress: Progress | None = None,
    baseline: bool = False,
) -> RunResult:
    """Run a scenario on one plant.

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
    if plant not in spec.plants:
        raise ScenarioError(spec.source, "plants", f"plant {plant!r} is not offered here")
    seed = spec.run.seed if seed is None else seed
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
        injector = Injector(spec.faults, period, seed_streams(seed)["faults"])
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
