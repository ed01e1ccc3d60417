"""One run: scenario -> plant -> law, every control period, into a columnar recording.

Seeds come from one tree: ``SeedSequence(seed)`` spawns a fixed list of named streams, so adding a
stream never changes the bits of another, and the same seed gives the same bits.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from formation_mj import scene
from formation_mj.errors import ScenarioError
from formation_mj.laws.tvf import TvfLaw, TvfParams
from formation_mj.plant import IdealUnicycle, MujocoDiffDrive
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
    timestep: float


def build_law(spec: ScenarioSpec) -> TvfLaw:
    """The law a scenario names, with its parameters."""
    return TvfLaw(TvfParams.from_spec(spec.law, spec.robots.n))


def initial_poses(spec: ScenarioSpec, rng: np.random.Generator) -> np.ndarray:
    """(N, 3) initial poses, perturbed by ``robots.jitter`` when it is positive."""
    poses = np.array(spec.robots.initial_poses, dtype=float)
    if spec.robots.jitter > 0:
        poses += rng.normal(0.0, spec.robots.jitter, poses.shape)
    return poses


def build_plant(
    spec: ScenarioSpec, plant: str, poses: np.ndarray
) -> IdealUnicycle | MujocoDiffDrive:
    """The named plant with the team at ``poses``."""
    period = spec.run.period(plant)
    if plant == "ideal":
        return IdealUnicycle(poses, period)
    model = scene.compile_scene(scene.compose(spec.robots.model, poses))
    key = f"run.plant_periods.{plant}" if plant in spec.run.plant_periods else "run.control_period"
    substeps = period_ratio(period, model.opt.timestep, spec.source, key)
    return MujocoDiffDrive(model, spec.robots.n, period, substeps)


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
    law = build_law(spec)
    sim = build_plant(spec, plant, initial_poses(spec, rngs["initial_poses"]))
    rec = Recording(t=np.arange(steps) * period)
    tick = max(1, steps // 100)
    start = time.perf_counter()
    for k in range(steps):
        t = k * period
        obs = sim.observe()
        command, signals = law(t, obs)
        ratio = sim.actuate(command)
        rec.write(
            k,
            {
                "poses": obs.poses,
                "velocities": obs.velocities,
                "commands": command,
                "demand_ratio": ratio,
                **signals,
            },
        )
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
        constants={
            "epsilon": law.epsilon,
            **law.eta,
            "max_acceleration_m_s2": sim.max_acceleration,
        },
        timestep=float(timestep.timestep) if timestep is not None else period,
    )
