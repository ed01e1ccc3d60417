"""One run: scenario -> plant -> law, every control period, into a columnar recording.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import time

import numpy as np

from formation_mj import plants
from formation_mj.errors import ConfigError, ScenarioError
from formation_mj.kinds import Law, Plant, Progress
from formation_mj.observations import columns
from formation_mj.recording import Recording, RunResult
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec

SEED_STREAMS = ("initial_poses", "sensors", "network", "disturbances")


def seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators, one per named stream, from a single root seed."""
    children = np.random.SeedSequence(seed).spawn(len(SEED_STREAMS))
    return {name: np.random.default_rng(c) for name, c in zip(SEED_STREAMS, children, strict=True)}


def sampled(law: Law, plant: Plant, rec: Recording, progress: Progress | None) -> None:
    """The digital loop: observe, command, hold over one period, record; every control period."""
    steps = len(rec.t)
    tick = max(1, steps // 100)
    for k in range(steps):
        obs = plant.observe()
        command, signals = law.step(float(rec.t[k]), obs)
        ratio = plant.actuate(command)
        if isinstance(command, np.ndarray):
            signals = {"commands": command, **signals}
        rec.write(k, {**columns(obs), "demand_ratio": ratio, **signals})
        plant.advance()
        if progress is not None and k % tick == 0:
            progress(k / steps)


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
    return law, sim


def run(
    spec: ScenarioSpec,
    plant: str = "mujoco",
    seed: int | None = None,
    duration: float | None = None,
    progress: Progress | None = None,
) -> RunResult:
    """Run a scenario on one plant.

    Args:
        spec: validated scenario.
        plant: ``ideal`` or ``mujoco``.
        seed: root seed; defaults to ``spec.run.seed``.
        duration: simulated time [s]; defaults to ``spec.run.duration``.
        progress: called with the completed fraction, about a hundred times per run.

    Raises:
        ScenarioError: the plant is not offered by the scenario, or the periods do not fit.
        DivergenceError: MuJoCo warned or the state became non-finite.
    """
    if plant not in spec.plants:
        raise ScenarioError(spec.source, "plants", f"plant {plant!r} is not offered here")
    seed = spec.run.seed if seed is None else seed
    duration = spec.run.duration if duration is None else duration
    period = spec.run.period(plant)
    steps = round(duration / period)
    if steps < 1:
        raise ScenarioError(spec.source, "run.duration", "shorter than one control period")
    law, sim = setup(spec, plant, seed)
    rec = Recording(t=np.arange(steps) * period)
    loop = PAPERS[spec.law.kind].loop(spec.law) or sampled
    start = time.perf_counter()
    loop(law, sim, rec, progress)
    wall = time.perf_counter() - start
    if progress is not None:
        progress(1.0)
    return RunResult(
        spec=spec,
        plant=plant,
        seed=seed,
        period=period,
        recording=rec,
        wall_time_s=wall,
        physics_steps=sim.physics_steps,
        sim_time_s=steps * period,
        timestep=sim.timestep,
        constants=dict(law.constants),
        counts=law.summary(),
        max_acceleration=sim.max_acceleration,
        limited=sim.limited,
        disturbances=sim.disturbances,
    )
