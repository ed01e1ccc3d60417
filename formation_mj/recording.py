"""What a run leaves behind: the columnar recording, the run's result, and its judged outcome.

Plain values (NumPy only): the runner fills them, metrics, claims and every output read them.
"""

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the scenario's validated spec; this module never needs pydantic itself
    from formation_mj.schema import ScenarioSpec


@dataclass
class Recording:
    """Columnar arrays of a run, one row per control step.

    Attributes:
        t: (K,) time of each control instant [s].
        columns: name -> (K, ...) array: the observation's arrays (``poses`` (K, N, 3),
            ``positions`` or ``x`` (K, N, 2), ``velocities`` ...), ``commands``, ``demand_ratio``
            (K, N), and the law's signals.
        budget: bytes the columns may take (None: no check).
        phases: wall seconds the loop spent in each of its phases (``observe``, ``law``,
            ``network``, ``actuate``, ``recording``, ``physics``), where the loop times them.
        runs: R where the rows are those of R runs (a batch), each row's arrays (R, ...): the
            columns are then (R, K, ...), run by run, so that a run's columns are contiguous
            views (:meth:`run`); None: one run.
    """

    t: np.ndarray
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    budget: int | None = None
    phases: dict[str, float] = field(default_factory=dict)
    runs: int | None = None
    _targets: list[tuple[str, np.ndarray]] = field(default_factory=list, repr=False)

    def reserve(self, size: float, key: str = "") -> None:
        """Check that ``size`` bytes fit in the budget before they are allocated.

        Raises:
            RecordingSizeError: they do not; ``key`` names the scenario key that sized them
                (empty: the run's length).
        """
        if self.budget is not None and size > self.budget:
            raise RecordingSizeError(size, self.budget, key)

    def write(self, k: int, row: dict[str, np.ndarray]) -> None:
        """Store row k. The first row allocates the columns: every row has the same names (a
        law's signals are the same every sample).

        Raises:
            RecordingSizeError: the first row, times the rows, is more than ``budget`` bytes.
            ValueError: a row's names are not the first row's.
        """
        if not self._targets:
            self._allocate(row)
        if len(row) != len(self._targets):
            raise ValueError(f"row {k} has {sorted(row)}, not {sorted(self.columns)}")
        if self.runs is None:
            for name, col in self._targets:
                col[k] = row[name]
        else:
            for name, col in self._targets:
                col[:, k] = row[name]

    def _allocate(self, row: dict[str, np.ndarray]) -> None:
        self.reserve(sum(np.asarray(v).nbytes for v in row.values()) * len(self.t))
        for name, value in row.items():
            value = np.asarray(value)
            if self.runs is None:
                shape = (len(self.t), *value.shape)
            else:
                shape = (self.runs, len(self.t), *value.shape[1:])
            col = self.columns[name] = np.zeros(shape, value.dtype)
            self._targets.append((name, col))

    def run(self, r: int, phases: dict[str, float]) -> "Recording":
        """Run r's recording of a batch's: its columns (K, ...) are views, C-contiguous."""
        own = {name: col[r] for name, col in self.columns.items()}
        return Recording(t=self.t.copy(), columns=own, phases=dict(phases))


class RecordingSizeError(MemoryError):
    """A run's recording would not fit in the memory it may take."""

    def __init__(self, size: float, budget: int, key: str = "") -> None:
        self.size, self.budget, self.key = size, budget, key
        super().__init__(
            f"the recording needs {size / 2**30:.3g} GiB, over {budget / 2**30:.3g} GiB"
        )


@dataclass
class RunResult:
    """Everything a run produced, before metrics.

    Attributes:
        spec: the scenario as it ran.
        plant: ``ideal`` or ``mujoco``.
        seed: the root seed.
        period: control period [s].
        recording: the columns.
        wall_time_s, sim_time_s: the loop's wall time and the simulated time [s] (wall times,
            here and in ``phase_s``, are not results: they differ between runs of one seed).
        physics_steps: integrator steps (continuous laws: right-hand-side evaluations).
        timestep: the plant's integration step [s].
        constants: the law's derived constants (name -> number).
        counts: the law's counts after the run (events, messages ...), see ``Law.summary``.
        max_acceleration: largest acceleration the plant's motors give [m/s^2] (inf: none).
        max_speed: largest speed the plant's motors give a robot [m/s] (inf: none).
        limited: whether the plant's actuators have limits (demand ratios mean something).
        disturbances: the plant's true constant disturbances per robot, where it has any.
        seed_draws: the inputs the seed drew (``catalog.SEED_STREAMS`` names); empty: none.
        raw_steps_per_s: bare ``mj_step`` on the same model, steps per wall second, where the run
            was asked to measure it (``runner.run(baseline=True)``).
    """

    spec: "ScenarioSpec"
    plant: str
    seed: int
    period: float
    recording: Recording
    wall_time_s: float
    physics_steps: int
    sim_time_s: float
    timestep: float
    constants: dict[str, float]
    counts: dict[str, Any]
    max_acceleration: float = float("inf")
    max_speed: float = float("inf")
    limited: bool = False
    disturbances: list[np.ndarray] | None = None
    seed_draws: tuple[str, ...] = ()
    raw_steps_per_s: float | None = None

    @property
    def first_trial(self) -> bool:
        """Whether this is its scenario's first trial (the file's seed): what a report details."""
        return self.seed == self.spec.run.seed

    @property
    def phase_s(self) -> dict[str, float]:
        """The loop's wall seconds per phase (``Recording.phases``)."""
        return self.recording.phases


def decimation(result: RunResult) -> np.ndarray:
    """(M,) indices of the recorded rows at the scenario's record period."""
    step = max(1, round(result.spec.run.record_period / result.period))
    return np.arange(0, len(result.recording.t), step)


@dataclass(frozen=True)
class ClaimResult:
    """Outcome of one claim.

    Attributes:
        id: claim id from the scenario.
        passed: whether the measured value satisfies the bound; None when the run ended before the
            claim's settling time (a shortened run), so it could not be checked.
        measured: the checked value (max after settling, or min over the run).
        bound: the bound it is checked against.
        margin: how far inside the bound (positive) or outside (negative) the measure is.
        source: the paper's result behind it.
        check: the kind of check (``below_after`` ...).
        after: the settling time of the check [s].
        robustness: where a fragility ensemble judged it (``fragility.mark``): ``mark``
            (``robust`` or ``fragile k/K``), ``members`` K, ``disagree`` k, and the members'
            ``margin_min`` and ``margin_max``; None where none did.
    """

    id: str
    passed: bool | None
    measured: float
    bound: float
    margin: float
    source: str
    check: str
    after: float
    robustness: dict | None = None

    def as_dict(self) -> dict:
        """JSON-ready dict (``robustness`` only where an ensemble judged the claim)."""
        out = asdict(self)
        if self.robustness is None:
            del out["robustness"]
        return out


@dataclass
class Outcome:
    """A run with its claim signals, metrics and claims."""

    result: RunResult
    series: dict[str, np.ndarray]
    metrics: dict[str, float]
    claims: list[ClaimResult]

    @property
    def passed(self) -> bool:
        """Whether no claim fails (claims a shortened run could not check do not count)."""
        return all(c.passed is not False for c in self.claims)
