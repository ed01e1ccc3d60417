"""One run: scenario -> plant -> law, every control period, into a columnar recording.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from formation_mj import laws, scene
from formation_mj.arms import ArmObservation, IdealArms, MujocoArms, Tolerance, compose_arms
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
    disturbances: list[np.ndarray] | None = None


def disturbances(spec: ScenarioSpec, rng: np.random.Generator) -> list[np.ndarray]:
    """Constant joint disturbances mu_i of (1b), elements uniform in [-bound, bound] (seed 004)."""
    bound = spec.law.disturbance_bound
    dofs = [len(q) for q in spec.robots.initial_q]
    return [rng.uniform(-bound, bound, n) for n in dofs]


def build_arms(spec: ScenarioSpec, plant: str, mu: list[np.ndarray]):
    """The arm team of seed 004 at its initial joint state, with its disturbances."""
    period = spec.run.period(plant)
    robots = spec.robots
    if plant == "ideal":
        return IdealArms(
            laws.arm_models(robots.models), robots.initial_q, robots.initial_dq, period, 1, mu
        )
    model = compose_arms(list(robots.models), arena="arena_arms")
    key = f"run.plant_periods.{plant}" if plant in spec.run.plant_periods else "run.control_period"
    substeps = period_ratio(period, model.opt.timestep, spec.source, key)
    return MujocoArms(
        model, robots.n, period, substeps, robots.initial_q, robots.initial_dq, mu, robots.models
    )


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
    """The recorded array fields of an observation (absent ones and per-robot tuples skipped: a
    law that has those records them padded)."""
    return {k: v for k, v in vars(obs).items() if isinstance(v, np.ndarray)}


def _run_continuous(law, sim, rec: Recording, progress: Callable[[float], None] | None) -> None:
    """A continuous-time law (seed 004): estimators first, then each arm in one adaptive solve.

    The estimators take nothing from the arms (Remark 6), so they run over the whole run first;
    masters are integrated before slaves, and under Remark 8 the slaves' estimators are run again
    with the masters' measured end effectors at every estimator step. Signals are evaluated at
    the control instants from the solutions.
    """
    t = rec.t
    duration = t[-1] + law.period if len(t) else 0.0
    grid = law.estimate(duration)
    tol = Tolerance(law.p.rtol, law.p.atol)
    n, m = law.n, law.m
    on_grid = np.rint(t / law.step).astype(int)  # sample instants on the estimator grid
    states: list[np.ndarray | None] = [None] * n
    dofs = [c.arm.n for c in law.controllers]
    if law.p.measured_masters:  # masters first, on the estimator grid, then Remark 8's slaves
        for i in range(m):
            states[i] = sim.solve_closed_loop(i, law, grid, tol)
            if progress is not None:
                progress(0.9 * (i + 1) / n)
        x_m = np.array(
            [[sim.sense(i, z[: dofs[i]], z[dofs[i] : 2 * dofs[i]])[0] for z in states[i]]
             for i in range(m)]
        ).transpose(1, 0, 2)  # fmt: skip
        law.estimate(duration, x_m)
        for i in range(m):
            states[i] = states[i][on_grid]
        todo = range(m, n)
    else:
        todo = range(n)
    for i in todo:
        states[i] = sim.solve_closed_loop(i, law, t, tol)
        if progress is not None:
            progress(0.9 * (i + 1) / n)
    for k, tk in enumerate(t):
        q = tuple(states[i][k, : dofs[i]] for i in range(n))
        dq = tuple(states[i][k, dofs[i] : 2 * dofs[i]] for i in range(n))
        sensed = [sim.sense(i, q[i], dq[i]) for i in range(n)]
        obs = ArmObservation(
            q, dq, np.array([x for x, _ in sensed]), np.array([v for _, v in sensed])
        )
        _, signals = law.signals(tk, obs, [states[i][k, 2 * dofs[i] :] for i in range(n)])
        rec.write(k, {**_columns(obs), "demand_ratio": np.ones(n), **signals})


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
    if spec.robots.arms:
        mu = disturbances(spec, rngs["disturbances"])
        sim = build_arms(spec, plant, mu)
    else:
        mu = None
        sim = build_plant(spec, plant, initial_poses(spec, rngs["initial_poses"]), law.command)
    rec = Recording(t=np.arange(steps) * period)
    tick = max(1, steps // 100)
    start = time.perf_counter()
    if getattr(law, "continuous", False):
        _run_continuous(law, sim, rec, progress)
    for k in range(steps if not getattr(law, "continuous", False) else 0):
        t = k * period
        obs = sim.observe()
        command, signals = law(t, obs)
        ratio = sim.actuate(command)
        if isinstance(command, np.ndarray):
            signals = {"commands": command, **signals}
        rec.write(k, {**_columns(obs), "demand_ratio": ratio, **signals})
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
        disturbances=mu,
        timestep=float(timestep.timestep) if timestep is not None else period,
    )
