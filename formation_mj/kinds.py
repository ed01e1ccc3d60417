"""The three shapes a paper plugs into: a ``Law``, a ``Plant`` it runs on, and its ``PaperKind``.

A paper is one folder under ``formation_mj/papers/`` whose ``kind.py`` builds one frozen
:class:`PaperKind`; ``formation_mj/registry.py`` lists it. The generic modules (spec, runner,
evaluate, outputs, report, rerun sink, sweep, cli) only ever look a paper up by the ``kind`` of a
scenario's ``[law]`` table. NumPy and the standard library only.
"""

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from formation_mj.observations import Observation
from formation_mj.recording import Outcome, Recording, RunResult

Signals = dict[str, np.ndarray]
Progress = Callable[[float], None]


class Law(Protocol):
    """A formation law over the whole team, vectorised over robots.

    Attributes:
        command: what it commands: ``unicycle`` (N, 2) (v [m/s], w [rad/s]), ``velocity`` (N, 2)
            planar velocities of the controlled points [m/s], or ``torque`` (N arrays of joint
            torques [N m]). The plant is built to take it.
        constants: numbers the law derives from its parameters (name -> value), reported beside
            the metrics; their names are the PaperKind's ``constants``.
        network: the law's communication layer (a ``network.Network``), where it has one: the
            runner reports the time spent in it apart from the law's own.

    A law whose period is compiled may also say ``motion`` (``"arc"``, ``"drift"``: the kinematic
    plant it steps, ``plants.kinematics``) and offer ``periods(plant, rec, k, last) -> periods
    stepped``, which steps every run from period k to last - 1 in one kernel call and writes
    their rows; on a plant of that motion, with no robot fault between them and no message lost,
    late or cut, the runner hands it every period after the first. Without: the sampled loop.

    Laws subclass this protocol to inherit ``summary`` and ``network``.
    """

    command: str
    constants: dict[str, float]
    network: Any = None

    def step(self, t: float, obs: Observation) -> tuple[Any, Signals]:
        """One sample at time t [s]: the command to hold until the next, and the signals to record
        (name -> array, one row per sample; the same names, shapes and types every sample)."""
        ...

    def summary(self) -> dict[str, Any]:
        """Counts of the run, read once at its end (events, messages ...): none by default."""
        return {}


class Plant(Protocol):
    """A team of robots that takes one command per control period: the only code that touches its
    MuJoCo data (or integrates the paper's ideal model).

    Attributes:
        name: ``ideal`` or ``mujoco``.
        n: number of robots.
        timestep: its integration step [s].
        physics_steps: integration steps taken so far.
        max_acceleration: largest acceleration its motors give [m/s^2] (inf: unlimited).
        max_speed: largest speed its motors give a robot [m/s] (inf: unlimited).
        limited: whether its actuators saturate (the demand ratios can exceed 1).
        disturbances: the true constant disturbances per robot, where the model has any.
    """

    name: str
    n: int
    timestep: float
    physics_steps: int
    max_acceleration: float
    max_speed: float
    limited: bool
    disturbances: list[np.ndarray] | None

    def observe(self) -> Observation:
        """The team's state now."""
        ...

    def actuate(self, command: Any) -> np.ndarray:
        """Hold ``command`` over the next period; returns (N,) demand / limit ratios."""
        ...

    def advance(self) -> None:
        """Integrate one control period; raises DivergenceError on a warning or a NaN."""
        ...


Loop = Callable[[Law, Plant, Recording, Progress | None], None]


class EachRun:
    """R runs of a law whose state is not arrays (seed 003's interval estimates): each run its own
    law, stepped in turn on its run's rows of the observation, the commands and signals stacked
    (R, ...). The batch's other parts (plant, recording) are arrays as for every law; a single run
    is a batch of one here too.

    Args:
        laws: one law per run, each of the plain one-run interface (``step``, ``summary``).
    """

    network = None

    def __init__(self, laws: list) -> None:
        self.laws, self.command = laws, laws[0].command
        self.constants = laws[0].constants

    def step(self, t: float, obs: Observation) -> tuple[np.ndarray, Signals]:
        """Every run's sample, run by run."""
        fields = {k: v for k, v in vars(obs).items() if isinstance(v, np.ndarray)}
        out = [
            law.step(t, dataclasses.replace(obs, **{k: v[r] for k, v in fields.items()}))
            for r, law in enumerate(self.laws)
        ]
        commands, signals = zip(*out, strict=True)
        return np.stack(commands), {k: np.stack([s[k] for s in signals]) for k in signals[0]}

    def summaries(self) -> list[dict[str, Any]]:
        """Each run's counts."""
        return [law.summary() for law in self.laws]


def produces(*names: str) -> Callable[[Callable], Callable]:
    """Declare the names of the series or metrics a function returns, at the function.

    The registry tests check that every paper's functions return exactly what they declare, and
    scenario files are checked against the declarations before any run.
    """

    def mark(fn: Callable) -> Callable:
        fn.produces = frozenset(names)
        return fn

    return mark


def _identity(config: Any, robots: Any, state: Any, rng: np.random.Generator) -> Any:
    return state


def _sampled(config: Any, plant: str) -> Loop | None:
    return None


@dataclass(frozen=True)
class PaperKind:
    """Everything the generic modules need to know of one paper.

    Attributes:
        name: the ``kind`` of its scenarios' ``[law]`` table, e.g. ``"mylaw"``.
        config: pydantic model of the ``[law]`` table (a ``schema.LawConfig``), with its own checks.
        build: ``(config, robots, period, rng) -> Law``: a fresh law for one run; ``robots`` is the
            validated ``[robots]`` table, ``period`` the control period [s], ``rng`` the seed
            tree's ``network`` stream.
        signals: ``(result) -> {name: (K,) array}``, the series its claims check; declared with
            :func:`produces`.
        metrics: functions ``(result, series) -> {name: float}``, each declared with
            :func:`produces`.
        constants: names of the law's ``constants``.
        points: the recorded (K, N, 2) column of the controlled points (drawn in recordings).
        figures: module holding ``FIGURES`` (name -> draw(outcomes, path)), imported only when
            figures are drawn; None for none.
        rerun: module holding ``log(sink, result)``, the paper's own rerun entities, imported only
            when a recording is asked for; None for the generic entities alone.
        arrange: ``(config, robots, initial state, rng) -> initial state``: order (or refuse) the
            robots before the plant is built; identity by default.
        loop: ``(config, plant) -> Loop or None``: a loop of its own for this configuration on
            this plant (``ideal``, ``mujoco``), or None for the generic sampled loop.
        report_rows: (label, metric names) rows of the report's cost table.
        report_tables: ``(groups) -> markdown lines`` of extra report sections over this paper's
            scenarios (each group: one scenario's outcomes, one per plant).
        sweep_report: ``(rows, plan, folder) -> markdown lines`` of the paper's own section of a
            sweep's report (``sweep.md``), from the sweep's rows and its plan (``sweep.plan``),
            drawing any figures it names into ``folder``; None for the generic table alone.
        batched: whether its law is over a run axis: ``build`` gives a law of one run whose
            class joins runs with ``stack(laws)`` (raising ValueError for runs it cannot join)
            and reports each run's counts with ``summaries()``, its arrays (R, N, ...); then a
            sweep's chunk or a bench scenario's trials are one batch (``runner.runs``): R runs one
            law call per period, each run bit for bit its own. Every run of a paper whose team's
            plants hold R runs (``plants.mobile``, ``plants.track``) and that has no loop of its
            own steps together there; a law without ``stack`` runs there one run at a time
            (``EachRun``).
        hypotheses: ``(spec, initial state) -> list of str``: why a point of the scenario's
            ``[domain]`` breaks the theorem's hypotheses that its ``[law]`` table's own checks
            cannot see (a start near a singular posture, robots that start too close); empty
            where it is inside; None: the generic checks alone (``domain.hypotheses``).
    """

    name: str
    config: type
    build: Callable[[Any, Any, float, np.random.Generator], Law]
    signals: Callable[[RunResult], Signals]
    metrics: tuple[Callable[[RunResult, Signals], dict[str, float]], ...]
    points: str
    constants: tuple[str, ...] = ()
    figures: str | None = None
    rerun: str | None = None
    arrange: Callable[[Any, Any, Any, np.random.Generator], Any] = _identity
    loop: Callable[[Any, str], Loop | None] = _sampled
    report_rows: tuple[tuple[str, tuple[str, ...]], ...] = ()
    report_tables: Callable[[list[list[Outcome]]], list[str]] | None = None
    sweep_report: Callable[[list[dict], dict, Path], list[str]] | None = None
    batched: bool = False
    hypotheses: Callable[[Any, Any], list[str]] | None = None

    @property
    def team(self) -> Literal["mobile", "arms", "track"]:
        """``mobile``, ``arms`` or ``track``: the module of ``formation_mj/plants/`` that builds its robots
        (its ``[law]`` model says which robots the law drives)."""
        return self.config.team

    @property
    def signal_names(self) -> frozenset[str]:
        """Names of the claim series."""
        return self.signals.produces

    @property
    def metric_names(self) -> frozenset[str]:
        """Names of its own metrics and of its law's constants (every run also has the costs of
        ``metrics.common``)."""
        return frozenset().union(*(f.produces for f in self.metrics), self.constants)
