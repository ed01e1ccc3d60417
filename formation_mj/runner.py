"""One run: scenario -> plant -> law, every control period, into a columnar recording.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from formation_mj import laws, scene
from formation_mj.errors import ScenarioError
from formation_mj.plant import (
    FrontPointDrive,
    IdealIntegrator,
    IdealUnicycle,
    MujocoDiffDrive,
    MujocoPoint,
)
from formation_mj.spec import ScenarioSpec, period_ratio

SEED_STREAMS = ("initial_poses", "sensors", "network", "disturbances")


def seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators, one per named stream, from a single root seed."""
    children = np.random.SeedSequence(seed).spawn(len(SEED_STREAMS))
    return {name: np.random.default_rng(c) for name, c in zip(SEED_STREAMS, children, strict=True)}


@dataclass
class Recording:
    """Columnar arrays of a run, one row per control step.

    Attributes:
        t: (K,) time of each control instant [s].
        columns: name -> (K, ...) array: ``poses`` (K, N, 3), ``velocities`` (K, N, 2),
            ``commands`` (K, N, 2) [m/s, rad/s], ``demand_ratio`` (K, N), and the law's signals.
    """

    t: np.ndarray
    columns: dict[str, np.ndarray] = field(default_factory=dict)

    def write(self, k: int, row: dict[str, np.ndarray]) -> None:
        """Store row k, allocating each column on first sight."""
        for name, value in row.items():
            col = self.columns.get(name)
            if col is None:
                value = np.asarray(value)
                col = self.columns[name] = np.zeros((len(self.t), *value.shape), value.dtype)
            col[k] = value


@dataclass
class RunResult:
    """Everything a run produced, before metrics."""

    spec: ScenarioSpec
    plant: str
    seed: int
    period: float
    recording: Recording
    wall_time_s: float
    physics_steps: int
    sim_time_s: float
    constants: dict[str, float]
    counts: dict[str, object]
    timestep: float


def initial_poses(spec: ScenarioSpec, rng: np.random.Generator) -> np.ndarray:
    """(N, 3) initial poses in the law's label order.

    Given poses are perturbed by ``robots.jitter`` when it is positive; random ones are uniform over
    the annulus (by area) with uniform headings.
    """
    robots = spec.robots
    if robots.initial_poses is not None:
        poses = np.array(robots.initial_poses, dtype=float)
        if robots.jitter > 0:
            poses += rng.normal(0.0, robots.jitter, poses.shape)
    else:
        poses = _random_poses(robots.random, rng, spec.source)
    return laws.arrange(spec, poses, rng)


def _random_poses(r, rng: np.random.Generator, source: str, tries: int = 10_000) -> np.ndarray:
    """(N, 3) poses uniform (by area) over an annulus, ``min_separation`` apart, uniform headings."""
    poses: list[np.ndarray] = []
    for _ in range(tries):
        radius = np.sqrt(rng.uniform(r.radius_min**2, r.radius_max**2))
        angle, heading = rng.uniform(0.0, 2 * np.pi), rng.uniform(-np.pi, np.pi)
        xy = np.array(r.center) + radius * np.array([np.cos(angle), np.sin(angle)])
        if all(np.hypot(*(xy - q[:2])) >= r.min_separation for q in poses):
            poses.append(np.array([xy[0], xy[1], heading]))
            if len(poses) == r.count:
                return np.array(poses)
    raise ScenarioError(
        "robots.random", "min_separation", f"cannot place {r.count} robots so far apart"
    )


def build_plant(spec: ScenarioSpec, plant: str, poses: np.ndarray, command: str = "unicycle"):
    """The named plant with the team at ``poses``, taking the law's kind of command.

    Args:
        command: ``unicycle`` for (v, w) laws, ``velocity`` for planar-velocity laws (on wheeled
            robots these drive the front point, ``robots.front_point`` ahead of the axle).
    """
    period = spec.run.period(plant)
    point = spec.robots.model == "point"
    if point and command == "unicycle":
        raise ScenarioError(spec.source, "robots.model", "this law commands (v, w): needs wheels")
    if plant == "ideal":
        sim = IdealIntegrator(poses, period) if point else IdealUnicycle(poses, period)
    else:
        try:
            model = scene.compile_scene(
                scene.compose(spec.robots.model, poses, freejoint=not point)
            )
        except ValueError as exc:  # MuJoCo's compiler and dm_control's parser raise ValueError
            first = str(exc).strip().splitlines()[0]
            raise ScenarioError(
                spec.source, "robots.model", f"cannot build the scene: {first}"
            ) from None
        key = (
            f"run.plant_periods.{plant}"
            if plant in spec.run.plant_periods
            else "run.control_period"
        )
        substeps = period_ratio(period, model.opt.timestep, spec.source, key)
        cls = MujocoPoint if point else MujocoDiffDrive
        sim = cls(model, spec.robots.n, period, substeps)
    if command == "velocity" and not point:
        if spec.robots.front_point is None:
            raise ScenarioError(
                spec.source, "robots.front_point", "required to steer wheeled robots"
            )
        sim = FrontPointDrive(sim, spec.robots.front_point)
    return sim


def decimation(result: RunResult) -> np.ndarray:
    """(M,) indices of the recorded rows at the scenario's record period."""
    step = max(1, round(result.spec.run.record_period / result.period))
    return np.arange(0, len(result.recording.t), step)


def _columns(obs) -> dict[str, np.ndarray]:
    """The recorded fields of an observation (absent ones skipped)."""
    return {k: v for k, v in vars(obs).items() if v is not None}


def run(
    spec: ScenarioSpec,
    plant: str = "mujoco",
    seed: int | None = None,
    duration: float | None = None,
    progress: Callable[[float], None] | None = None,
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
    rngs = seed_streams(seed)
    law = laws.build(spec, period, rngs["network"])
    sim = build_plant(spec, plant, initial_poses(spec, rngs["initial_poses"]), law.command)
    rec = Recording(t=np.arange(steps) * period)
    tick = max(1, steps // 100)
    start = time.perf_counter()
    for k in range(steps):
        t = k * period
        obs = sim.observe()
        command, signals = law(t, obs)
        ratio = sim.actuate(command)
        rec.write(k, {**_columns(obs), "commands": command, "demand_ratio": ratio, **signals})
        sim.advance()
        if progress is not None and k % tick == 0:
            progress(k / steps)
    wall = time.perf_counter() - start
    if progress is not None:
        progress(1.0)
    timestep = getattr(getattr(sim, "model", None), "opt", None)
    return RunResult(
        spec=spec,
        plant=plant,
        seed=seed,
        period=period,
        recording=rec,
        wall_time_s=wall,
        physics_steps=sim.physics_steps,
        sim_time_s=steps * period,
        counts=law.summary() if hasattr(law, "summary") else {},
        constants={
            **law.constants,
            "max_acceleration_m_s2": sim.max_acceleration,
        },
        timestep=float(timestep.timestep) if timestep is not None else period,
    )
