"""The generic part of a scenario file, as frozen pydantic models; each paper's ``[law]`` table is
its own model (``papers/<paper>/config.py``, a :class:`LawConfig`), chosen by ``law.kind``.

Validators raise :class:`~formation_mj.errors.ConfigError` to name a precise key; ``spec.load`` turns
every error into one line naming the file and the key.
"""

import itertools
import math
import re
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    Strict,
    ValidationInfo,
    field_validator,
    model_validator,
)

from formation_mj.catalog import PLANTS, fault_draws, study_grid, team_draws
from formation_mj.errors import ConfigError
from formation_mj.resources import data_dir

PlantName = Literal["ideal", "mujoco"]
# Every number of a scenario is an SI quantity of a laboratory-scale team (metres, seconds,
# radians, gains of order one to a thousand). Beyond 1e6 none means anything, and the laws' squares
# and exponentials of it leave the range of a double: such a value is refused, not run.
MAGNITUDE = 1e6
# Robots of one team: a scene of a thousand bodies is already far beyond any paper here.
MAX_ROBOTS = 1000
# Strict: "2" or true is not a number here (a strict float still takes an integer).
Positive = Annotated[float, Strict(), Field(gt=0, le=MAGNITUDE, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0, le=MAGNITUDE, allow_inf_nan=False)]
Finite = Annotated[float, Strict(), Field(ge=-MAGNITUDE, le=MAGNITUDE, allow_inf_nan=False)]
Count = Annotated[int, Strict(), Field(ge=1, le=MAX_ROBOTS)]
Fraction = Annotated[float, Strict(), Field(gt=0, lt=1, allow_inf_nan=False)]
Probability = Annotated[float, Strict(), Field(ge=0, lt=1, allow_inf_nan=False)]
Vec2 = tuple[Finite, Finite]


class Frozen(BaseModel):
    """A table of a scenario file: unknown keys refused, immutable once validated."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Paper(Frozen):
    """Which paper, and which part of it, the scenario reproduces."""

    seed: str
    citation: str
    section: str


class Run(Frozen):
    """Length, seed and sampling of a run.

    Attributes:
        duration: simulated time [s].
        seed: root of the seed tree.
        control_period: period of the digital controller [s]; on MuJoCo a whole multiple of the MJCF
            timestep.
        plant_periods: per-plant override of ``control_period`` [s].
        record_period: period of the stored trajectory [s] (metrics use every control step).
        trials: independent runs ``bench`` makes on each plant, seeds ``seed`` to
            ``seed + trials - 1`` (a hardware paper's table is over several trials); its report
            details the first and counts the claims of all.
    """

    duration: Positive
    seed: Annotated[int, Strict(), Field(ge=0, lt=2**63)] = 0
    control_period: Positive
    plant_periods: dict[PlantName, Positive] = {}
    record_period: Positive = 0.05
    trials: Annotated[int, Strict(), Field(ge=1, le=1000)] = 1

    def period(self, plant: str) -> float:
        """Control period [s] used on ``plant``."""
        return self.plant_periods.get(plant, self.control_period)

    def period_key(self, plant: str) -> str:
        """The key that sets the control period on ``plant``, for error messages."""
        return f"run.plant_periods.{plant}" if plant in self.plant_periods else "run.control_period"

    def periods(self) -> dict[str, float]:
        """Every control period the file sets, by the key that sets it."""
        return {
            "run.control_period": self.control_period,
            **{f"run.plant_periods.{p}": h for p, h in self.plant_periods.items()},
        }

    @model_validator(mode="after")
    def _record_period(self) -> "Run":
        if self.record_period < self.control_period:
            raise ConfigError("run.record_period", "shorter than run.control_period")
        for key, h in self.periods().items():
            ratio = self.record_period / h
            if abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise ConfigError(key, "run.record_period is not a whole multiple of it")
        return self


class RandomPlacement(Frozen):
    """Initial positions drawn from the seed: uniform over an annulus, headings uniform.

    Attributes:
        count: number of robots N.
        center: centre of the annulus [m].
        radius_min: inner radius [m] (a robot on the target has no direction to circle).
        radius_max: outer radius [m].
        min_separation: draws closer than this to an earlier robot are redrawn [m] (bodies must
            not start inside each other).
    """

    count: Count
    center: Vec2 = (0.0, 0.0)
    radius_min: NonNegative
    radius_max: Positive
    min_separation: NonNegative = 0.0

    @model_validator(mode="after")
    def _annulus(self) -> "RandomPlacement":
        if self.radius_min >= self.radius_max:
            raise ConfigError("robots.random.radius_min", "must be below radius_max")
        return self


class Sonar(Frozen):
    """The ultrasonic rangefinder on a servo of the track's sonar robots, and its faults.

    Attributes:
        range: r_v [m]: readings beyond it are discarded (no reading, n.a.).
        noise: delta_max [m]: the bound of the measurement noise |delta| <= delta_max (uniform
            within it).
        near: readings below it are discarded [m].
        positions: servo positions each way (forward and backward), ``spacing`` apart.
        spacing: angle between servo positions [rad].
        readings: readings per servo position; the median of those kept is the proximity
            distance.
        beam: half-angle of the sonar's beam [rad]: the MuJoCo plant casts ``rays`` rays across
            it and reads the nearest return.
        rays: rays across the beam (MuJoCo plant).
        miss: probability that one reading returns no echo (MuJoCo plant).
        obstruction: probability that the readings of one servo position are of a foreign object
            at a random distance, a false reading (MuJoCo plant).
        echoes: probability that one reading is another robot's ping, heard at half the distance
            between the sonars (MuJoCo plant).
    """

    range: Positive = 1.0
    noise: NonNegative = 0.02
    near: NonNegative = 0.05
    positions: Count = 3
    spacing: Positive = 7 * math.pi / 36
    readings: Count = 8
    beam: NonNegative = 0.26
    rays: Count = 5
    miss: Probability = 0.0
    obstruction: Probability = 0.0
    echoes: Probability = 0.0


class Departure(Frozen):
    """A robot's fault at an iteration of a track team.

    Attributes:
        robot: which robot (1 is the leader).
        iteration: the iteration (control period, from 0) at which it happens.
    """

    robot: Count
    iteration: Annotated[int, Strict(), Field(ge=0, le=10**6)]


class Track(Frozen):
    """Sonar robots on a taped circle: the circle, where the robots start, their sonar, and the
    faults of the run.

    Attributes:
        count: number of robots N.
        radius: R, radius of the taped circle [m].
        spacing: [low, high) of the initial phase gaps theta_{i+1}(0) - theta_i(0), drawn
            uniformly from the seed, robot 1 (the leader) at a uniform random phase [rad].
        unseen: raise ``low`` to the visibility cone phi_v = 2 arcsin(r_v / 2R), so that no
            robot sees the one ahead of it at the start.
        body: diameter of a robot's round shell [m] (``mjcf/sonar.xml``): no two robots may
            start closer, centre to centre.
        sonar: the rangefinder.
        leaves: robots that leave the track at an iteration (gone from the pause before it).
        stalls: robots whose motors stop at an iteration, whatever they command.
    """

    count: Annotated[int, Strict(), Field(ge=2, le=MAX_ROBOTS)]
    radius: Positive = 0.7
    spacing: tuple[Positive, Positive]
    unseen: bool = True
    body: Positive = 0.14
    sonar: Sonar = Sonar()
    leaves: tuple[Departure, ...] = ()
    stalls: tuple[Departure, ...] = ()

    @property
    def visibility(self) -> float:
        """phi_v = 2 arcsin(r_v / 2R) [rad]: the phase gap within which a sonar sees a robot."""
        return 2 * math.asin(self.sonar.range / (2 * self.radius))

    def spacing_range(self) -> tuple[float, float]:
        """[low, high) the initial gaps are drawn from [rad]."""
        low, high = self.spacing
        return (max(low, self.visibility) if self.unseen else low), high

    @model_validator(mode="after")
    def _geometry(self) -> "Track":
        if self.sonar.range >= 2 * self.radius:
            raise ConfigError(
                "robots.track.sonar.range",
                f"r_v = {self.sonar.range:g} m reaches across the circle (2R = "
                f"{2 * self.radius:g} m): the visibility cone 2 arcsin(r_v / 2R) does not exist",
            )
        if self.sonar.near >= self.sonar.range:
            raise ConfigError("robots.track.sonar.near", "must be below sonar.range")
        low, high = self.spacing_range()
        if low >= high:
            why = f" (raised to phi_v = {self.visibility:.3f} rad by unseen)" * self.unseen
            raise ConfigError("robots.track.spacing", f"low {low:.3f}{why} is not below high")
        if 2 * self.radius * math.sin(min(low, math.pi) / 2) <= self.body:
            raise ConfigError(
                "robots.track.spacing",
                f"robots {low:.3f} rad apart on R = {self.radius:g} m overlap (shells "
                f"{self.body:g} m across)",
            )
        if (self.count - 1) * high + low > 2 * math.pi:
            raise ConfigError(
                "robots.track.spacing",
                f"{self.count - 1} gaps up to {high:g} rad and a closing gap of at least "
                f"{low:.3f} rad do not fit on the circle (2 pi)",
            )
        for key, faults in (("leaves", self.leaves), ("stalls", self.stalls)):
            for k, f in enumerate(faults):
                if f.robot > self.count:
                    raise ConfigError(
                        f"robots.track.{key}.{k}.robot", f"robot {f.robot} of N = {self.count}"
                    )
        if len({f.robot for f in self.leaves}) >= self.count - 1:
            raise ConfigError("robots.track.leaves", "at least two robots must stay")
        return self


def arm_dof(name: str) -> int:
    """Number of hinge joints of an arm MJCF (``joint1``, ``joint2``, ...)."""
    text = (data_dir("mjcf") / f"{name}.xml").read_text(encoding="utf-8")
    return len(set(re.findall(r'<joint[^>]*name="(joint\d+)"', text)))


class Robots(Frozen):
    """The team: mobile robots (one MJCF model, initial poses) or arms (one model each, joints).

    Attributes:
        model: MJCF file name under ``mjcf/`` (without ``.xml``) of every mobile robot.
        initial_poses: (N, 3) rows of x [m], y [m], theta [rad]; or
        random: positions drawn from the seed.
        jitter: std. dev. of a Gaussian perturbation of the initial poses drawn from the seed
            [m, m, rad]; 0 keeps them exact.
        front_point: distance of the controlled point ahead of a diff-drive robot's axle [m],
            for laws that command a planar velocity (the front-point mapping of seed 001, eq. (3)).
        models: one MJCF file name per robot, for a team of arms.
        initial_q: N rows of initial joint angles [rad], one per arm (with ``models``).
        initial_dq: N rows of initial joint rates [rad/s] (arms; default rest).
        initial_q_spread: arms: every initial joint angle moved by a draw uniform in
            [-spread, spread] [rad] from the seed (a sweep of starts around ``initial_q``); 0
            keeps them exact.
        disturbance_bound: arms (required): the elements of each arm's constant joint
            disturbance mu_i of (1b) are drawn uniformly from [-bound, bound] [N m], from the
            seed; 0 for none.
        track: sonar robots on a taped circle, placed from the seed, instead of poses.
    """

    model: str = "diffdrive"
    initial_poses: tuple[tuple[Finite, Finite, Finite], ...] | None = Field(None, min_length=1)
    random: RandomPlacement | None = None
    jitter: NonNegative = 0.0
    front_point: Positive | None = None
    models: tuple[str, ...] | None = Field(None, min_length=1)
    initial_q: tuple[tuple[Finite, ...], ...] | None = Field(None, min_length=1)
    initial_dq: tuple[tuple[Finite, ...], ...] | None = None
    initial_q_spread: NonNegative = 0.0
    disturbance_bound: NonNegative | None = None
    track: Track | None = None

    @property
    def n(self) -> int:
        """Number of robots."""
        if self.track is not None:
            return self.track.count
        if self.initial_q is not None:
            return len(self.initial_q)
        return len(self.initial_poses) if self.initial_poses is not None else self.random.count

    @property
    def team(self) -> str:
        """``arms`` (joint states), ``track`` (robots on a taped circle) or ``mobile`` (poses)."""
        if self.track is not None:
            return "track"
        return "arms" if self.models is not None else "mobile"

    @property
    def seed_draws(self) -> tuple[str, ...]:
        """The seed streams the team draws from: random or jittered poses, bounded disturbances."""
        return team_draws(vars(self))

    @field_validator("model")
    @classmethod
    def _model_exists(cls, v: str) -> str:
        if not (data_dir("mjcf") / f"{v}.xml").is_file():
            raise ValueError(f"no MJCF file mjcf/{v}.xml")
        return v

    @model_validator(mode="after")
    def _one_placement(self) -> "Robots":
        if self.track is not None:
            if self.models or self.initial_poses or self.random or self.initial_q:
                raise ConfigError("robots.track", "a track team is placed by it: give no poses")
            if self.jitter or self.disturbance_bound is not None or self.front_point is not None:
                raise ConfigError(
                    "robots.track", "jitter, disturbance_bound and front_point are not for a track"
                )
            if self.model != "sonar":
                raise ConfigError("robots.model", "a track team is of sonar robots (sonar)")
            return self
        if self.models is None:
            if self.initial_q is not None or self.initial_dq is not None:
                raise ConfigError("robots", "initial_q and initial_dq are for arms: give models")
            if self.initial_q_spread:
                raise ConfigError("robots.initial_q_spread", "a spread of joint angles is for arms")
            if self.disturbance_bound is not None:
                raise ConfigError("robots.disturbance_bound", "a joint disturbance is for arms")
            if (self.initial_poses is None) == (self.random is None):
                raise ConfigError("robots", "give exactly one of initial_poses and random")
            return self
        for k, name in enumerate(self.models):
            if not (data_dir("mjcf") / f"{name}.xml").is_file():
                raise ConfigError(f"robots.models.{k}", f"no MJCF file mjcf/{name}.xml")
            if arm_dof(name) < 2:
                raise ConfigError(
                    f"robots.models.{k}",
                    f"mjcf/{name}.xml is not an arm (hinges joint1, joint2, ...)",
                )
        if self.initial_q is None or self.initial_poses is not None or self.random is not None:
            raise ConfigError("robots", "arms (models) take initial_q, not poses")
        if self.disturbance_bound is None:
            raise ConfigError(
                "robots.disturbance_bound",
                "required for arms: the bound of the joint disturbances mu_i [N m], 0 for none",
            )
        if len(self.initial_q) != len(self.models):
            raise ConfigError(
                "robots.initial_q", f"{len(self.initial_q)} rows for {len(self.models)} arms"
            )
        rows = self.initial_dq if self.initial_dq is not None else self.initial_q
        if len(rows) != len(self.models):
            raise ConfigError("robots.initial_dq", f"{len(rows)} rows for {len(self.models)} arms")
        for key, table in (("initial_q", self.initial_q), ("initial_dq", rows)):
            for k, (row, name) in enumerate(zip(table, self.models, strict=True)):
                if len(row) != arm_dof(name):
                    raise ConfigError(
                        f"robots.{key}.{k}", f"{name} has {arm_dof(name)} joints, got {len(row)}"
                    )
        return self


class WeightedEdge(Frozen):
    """Edge (j, i) of a communication graph: robot ``to`` hears robot ``from`` with weight w_ij."""

    source: Annotated[int, Strict(), Field(ge=1, le=MAX_ROBOTS, alias="from")]
    to: Count
    w: Positive = 1.0


def check_edges(edges, n: int, rule=None, key: str = "law.edges") -> None:
    """Endpoints among robots 1..n, no self-loops or duplicates, and a law's own ``rule``: an edge
    -> None, or (key suffix, message) for an edge the law forbids; errors name ``key``.k."""
    pairs = set()
    for k, e in enumerate(edges):
        for end, v in (("from", e.source), ("to", e.to)):
            if v > n:
                raise ConfigError(f"{key}.{k}.{end}", f"robot {v} does not exist (N = {n})")
        if e.source == e.to:
            raise ConfigError(f"{key}.{k}", "self-loop")
        if rule is not None and (bad := rule(e)) is not None:
            raise ConfigError(f"{key}.{k}{bad[0]}", bad[1])
        if (e.source, e.to) in pairs:
            raise ConfigError(f"{key}.{k}", "duplicate edge")
        pairs.add((e.source, e.to))


class LawConfig(Frozen):
    """Base of every paper's ``[law]`` table.

    Attributes:
        kind: the paper's registered name.
    """

    kind: str
    team: ClassVar[Literal["mobile", "arms", "track"]] = "mobile"  # the robots its law drives

    def check(self, robots: Robots, run: Run) -> None:
        """Consistency with the team and the run; raise ConfigError naming the key."""

    @property
    def seed_draws(self) -> tuple[str, ...]:
        """The seed streams (``catalog.SEED_STREAMS``) the law draws from in this configuration
        (lossy networks, noisy sensors), as its paper's package says (``registry``)."""
        from formation_mj.registry import PAPERS  # the registry names the configs: import late

        return PAPERS.seed_draws(self.kind, self.model_dump())


# Longest message delay [samples]: the degradation sweep reaches 20; beyond 10^4 a message is lost.
MAX_DELAY = 10_000
Time = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=True)]  # [s]; inf: to the run's end


class LinkFault(Frozen):
    """A link that drops out over a window: robot ``to`` hears nothing from robot ``from``.

    Attributes:
        source: j, 1-based (the key ``from``); to: i, 1-based.
        start, end: the window [s] (end = inf: to the run's end).
    """

    source: Annotated[int, Strict(), Field(ge=1, le=MAX_ROBOTS, alias="from")]
    to: Count
    start: Time = 0.0
    end: Time = math.inf


class RobotFault(Frozen):
    """A robot that misbehaves over a window.

    ``silent``: it sends nothing (its neighbours keep what they last heard); ``stopped``: its
    commands are zero (its motors hold it still); ``sensor``: what the law reads of its position
    is off by ``bias`` [m] plus Gaussian ``noise`` [m] (standard deviation, per axis and sample,
    from the seed's ``faults`` stream), while the recording keeps the truth.
    """

    robot: Count
    fault: Literal["silent", "stopped", "sensor"]
    start: Time = 0.0
    end: Time = math.inf
    bias: Vec2 = (0.0, 0.0)
    noise: NonNegative = 0.0

    @model_validator(mode="after")
    def _sensor_only(self) -> "RobotFault":
        if self.fault != "sensor" and (self.bias != (0.0, 0.0) or self.noise > 0):
            raise ConfigError(
                "bias",
                f"a {self.fault} robot has no sensor fault: bias and noise "
                'belong to fault = "sensor"',
            )
        return self


class Faults(Frozen):
    """What goes wrong in a run, applied by the communication layer (``network``) and between the
    plant and the law (``faults``), never inside a law.

    Attributes:
        loss: probability that one message on one link is lost (the seed's ``network`` stream).
        delay: samples between a send and its delivery.
        links: links that drop out over a window.
        robots: robots that fall silent, stop or read wrong.
    """

    loss: Probability = 0.0
    delay: Annotated[int, Strict(), Field(ge=0, le=MAX_DELAY)] = 0
    links: tuple[LinkFault, ...] = ()
    robots: tuple[RobotFault, ...] = ()

    @property
    def seed_draws(self) -> tuple[str, ...]:
        """The seed streams the faults draw from."""
        return fault_draws(self.model_dump())

    @property
    def communication(self) -> bool:
        """Whether any fault acts on messages."""
        return bool(
            self.loss or self.delay or self.links or any(f.fault == "silent" for f in self.robots)
        )

    def check(self, n: int, team: str) -> None:
        """Robots and links exist, windows open before they close, robot faults act on mobile
        robots' commands and positions."""
        for k, link in enumerate(self.links):
            for end in ("source", "to"):
                if getattr(link, end) > n:
                    key = "from" if end == "source" else "to"
                    raise ConfigError(f"faults.links.{k}.{key}", f"the team has {n} robots")
            if link.source == link.to:
                raise ConfigError(f"faults.links.{k}.to", "a robot has no link to itself")
            if link.start >= link.end:
                raise ConfigError(f"faults.links.{k}.end", "the window closes before it opens")
        for k, f in enumerate(self.robots):
            if f.robot > n:
                raise ConfigError(f"faults.robots.{k}.robot", f"the team has {n} robots")
            if f.start >= f.end:
                raise ConfigError(f"faults.robots.{k}.end", "the window closes before it opens")
            if f.fault != "silent" and team != "mobile":
                raise ConfigError(
                    f"faults.robots.{k}.fault",
                    f"{f.fault} acts on a mobile robot's commands and position; this team is {team}",
                )


class Degradation(Frozen):
    """A degradation study: the scenario swept along one numeric key (a fault's loss probability,
    a delay) on one plant over many seeds, as each claim's pass rate and margin against that key
    (``degradation.py``). ``bench`` runs it in place of the scenario's own runs; it is the sweep
    ``formation-mj sweep NAME --plant PLANT --seeds SEEDS --seed-start RUN_SEED --grid
    KEY=VALUES``; ``run.trials`` does not enter it.

    Attributes:
        key: a scenario key, as ``--set`` names it (``faults.loss``).
        values: the points along it, increasing, as ``--set`` would read them (an integer stays one).
        plant: the plant the study runs on.
        seeds: seeds ``run.seed`` to ``run.seed + seeds - 1`` at every point.
    """

    key: Annotated[str, Field(min_length=1)]
    values: tuple[Annotated[int, Strict()] | Finite, ...] = Field(min_length=2)
    plant: PlantName
    seeds: Annotated[int, Strict(), Field(ge=1, le=1000)] = 20

    @field_validator("key")
    @classmethod
    def _swept(cls, key: str) -> str:
        if key.strip() == "run.trials":  # as sweep --grid: a sweep's runs are its seeds
            raise ConfigError("degradation.key", "run.trials is bench's; a study runs its seeds")
        return key

    @field_validator("values")
    @classmethod
    def _increasing(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        if any(b <= a for a, b in itertools.pairwise(values)):
            raise ConfigError("degradation.values", "must increase")
        return values

    @property
    def grid(self) -> str:
        """The study as one ``--grid`` axis (``catalog.study_grid`` reads the file alike)."""
        return study_grid(self.model_dump())


class Claim(Frozen):
    """A paper's promise as an executable check over a recorded signal.

    ``below_after``: max of the signal over t >= after is <= bound.
    ``min_at_least``: min of the signal over the whole run is >= bound - allowance, where
    ``allowance`` names a metric (e.g. the distance a sampled controller cannot react within).
    ``min_above``: min over the run is > bound. ``max_at_most``: max over the run is <= bound.
    ``max_below``: max over the run is < bound. ``above_after``: min over t >= after is >= bound.
    A signal may also name a scalar metric.
    """

    id: str
    signal: str
    check: Literal[
        "below_after", "above_after", "min_at_least", "min_above", "max_at_most", "max_below"
    ]
    bound: Finite
    after: NonNegative = 0.0
    allowance: str = ""
    source: str
    why: str = ""


class Published(Frozen):
    """A number the paper publishes, beside the metric it is compared with."""

    quantity: str
    paper: str
    metric: str


class TaskPath(Frozen):
    """The path of a task's leader (a virtual point every law is told of).

    Attributes:
        path: ``orbit`` (a unicycle's circle from ``start`` at ``speed`` and ``turn_rate``) or
            ``quadrifolium`` (m(t) = a sin(2 w t) [cos w t, sin w t] about ``start``'s point).
        start: x [m], y [m], heading [rad] at t = 0 (the quadrifolium: its centre; 0 heading).
        speed, turn_rate: the orbit's v [m/s] and omega [rad/s].
        amplitude, period: the quadrifolium's lobe length a [m] and 2 pi / w [s].
    """

    path: Literal["orbit", "quadrifolium"]
    start: tuple[Finite, Finite, Finite] = (0.0, 0.0, 0.0)
    speed: Positive | None = None
    turn_rate: Finite | None = None
    amplitude: Positive | None = None
    period: Positive | None = None

    def check(self, key: str) -> None:
        """Its path's keys, and no other path's; errors name ``key`` (where the path sits)."""
        keys = {"orbit": ("speed", "turn_rate"), "quadrifolium": ("amplitude", "period")}
        for name in keys[self.path]:
            if getattr(self, name) is None:
                raise ConfigError(f"{key}.{name}", f"required for the {self.path}")
        for other, names in keys.items():
            for name in names:
                if other != self.path and getattr(self, name) is not None:
                    raise ConfigError(f"{key}.{name}", f"not used by the {self.path}")
        if self.path == "orbit" and self.turn_rate == 0:
            raise ConfigError(f"{key}.turn_rate", "0 is no orbit")
        if self.path == "quadrifolium" and self.start[2] != 0:
            raise ConfigError(f"{key}.start", "the quadrifolium is not turned: heading 0")

    def leader(self):
        """The path as a ``leaders`` callable."""
        from formation_mj.leaders import Circle, Quadrifolium, Shifted

        if self.path == "orbit":
            return Circle(self.start, self.speed, self.turn_rate)
        return Shifted(Quadrifolium(self.amplitude, 2 * math.pi / self.period), self.start[:2])


class Task(Frozen):
    """A formation task that several laws run on (``scenarios/tasks/``): the same robots, starts,
    leader, formation, graph and claims meet every law; each law's mapping (``TASK`` in its
    config module, ``registry.Registry.task``) fills in its own ``[law]`` table from it.

    Attributes:
        name: the task's name in the comparison tables.
        leader: the leader's path.
        formation: c_i, the place of robot i's axle midpoint about the leader's point, world
            frame [m] (the task judges axle midpoints: where the robots are).
        edges: who hears whom (``to`` hears ``from``).
        pins: the robots that hear the leader, 1-based.
    """

    name: str
    leader: TaskPath
    formation: tuple[Vec2, ...] = Field(min_length=1, max_length=MAX_ROBOTS)
    edges: tuple[WeightedEdge, ...] = ()
    pins: tuple[Count, ...] = Field(min_length=1)

    def fill(self, law: dict, values: dict, also: tuple[str, ...] = ()) -> dict:
        """A law's ``[law]`` table: the file's keys and ``values``, the keys the task states (so
        that a task is stated once); a file that gives one of them, or one of ``also`` (keys the
        task's values replace), is refused naming ``law.KEY``."""
        for key in (*values, *also):
            if key in law:
                raise ConfigError(f"law.{key}", "stated by the task ([task]): give it there")
        return {**law, **values}

    def edge_tables(self) -> list[dict]:
        """The graph's edges as ``[law]`` tables take them (``from``, ``to``, ``w``)."""
        return [{"from": e.source, "to": e.to, "w": e.w} for e in self.edges]

    def check(self, robots: "Robots") -> None:
        """Wheeled robots (the task judges their axle midpoints), the places fit the team, the
        leader's path has its keys, every robot is pinned once at most, and the graph has a
        spanning tree rooted at the leader."""
        n = robots.n
        if robots.team != "mobile" or robots.model == "point":
            raise ConfigError("robots.model", "a task's robots are wheeled (it judges their axles)")
        if len(self.formation) != n:
            raise ConfigError("task.formation", f"{len(self.formation)} places for {n} robots")
        self.leader.check("task.leader")
        check_edges(self.edges, n, key="task.edges")
        for k, p in enumerate(self.pins):
            if p > n:
                raise ConfigError(f"task.pins.{k}", f"robot {p} does not exist (N = {n})")
        if len(set(self.pins)) != len(self.pins):
            raise ConfigError("task.pins", "a robot is pinned twice")
        import numpy as np  # here: reading a scenario list-wise needs no numerics

        from formation_mj.graph import FormationGraph

        heard = np.zeros((n + 1, n + 1))  # the leader as node n, heard by the pinned robots
        for e in self.edges:
            heard[e.to - 1, e.source - 1] = 1.0
        heard[[p - 1 for p in self.pins], n] = 1.0
        if missing := FormationGraph(heard, leader=n).unreachable():
            names = ", ".join(f"R{i + 1}" for i in missing)
            raise ConfigError("task.edges", f"no spanning tree rooted at the leader: {names}")


# A domain variable's key: a --set path whose ``*`` segments span every row of a list (each robot).
DOMAIN_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+|\*))*$")


class Variable(Frozen):
    """One input a paper's theorem quantifies over, as a range of scenario values.

    Attributes:
        name: its name in tables and in ``falsify.json``.
        key: the scenario key it sets, as ``--set`` names it; a ``*`` segment spans every row of
            the list there (``robots.initial_poses.*.0``: every robot's x), each a variable of its
            own. ``robots.initial_poses`` of a team placed at random spans the poses its seed draws.
        low, high: the range, in the key's unit (with ``offset``: around the shipped value).
        distribution: ``uniform``, or ``log-uniform`` (a positive range, uniform in its log).
        offset: the range is added to the shipped value (a neighbourhood of the paper's start).
        source: where the range comes from: ``paper: ...`` (its text) or ``choice: ...`` (this
            file's, and why).
    """

    name: Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_-]*$")]
    key: Annotated[str, Field(pattern=DOMAIN_KEY.pattern)]
    low: Finite
    high: Finite
    distribution: Literal["uniform", "log-uniform"] = "uniform"
    offset: bool = False
    source: Annotated[str, Field(pattern=r"^(paper|choice): \S")]

    def check(self, k: int) -> None:
        """A range that holds points, and the shipped value among them where it is the origin."""
        key = f"domain.variables.{k}"
        if self.low >= self.high:
            raise ConfigError(f"{key}.high", f"empty range [{self.low:g}, {self.high:g}]")
        if self.offset and not self.low <= 0 <= self.high:
            raise ConfigError(f"{key}.low", "an offset range must hold 0 (the shipped value)")
        if self.distribution == "log-uniform" and (self.offset or self.low <= 0):
            raise ConfigError(f"{key}.distribution", "log-uniform needs a positive range")


class Region(Frozen):
    """Where a domain's robots may start: positions within an annulus about a centre.

    Attributes:
        center: its centre [m]; radius_min, radius_max: its radii [m].
    """

    center: Vec2 = (0.0, 0.0)
    radius_min: NonNegative = 0.0
    radius_max: Positive

    @model_validator(mode="after")
    def _annulus(self) -> "Region":
        if self.radius_min >= self.radius_max:
            raise ConfigError("domain.within.radius_min", "must be below radius_max")
        return self


Runs = Annotated[int, Strict(), Field(ge=1, le=100_000)]


class Attack(Frozen):
    """How ``bench --suite attack`` attacks a domain's headline promises: ``falsify`` with CMA-ES
    and with the random baseline at the same budget, on each plant named.

    Attributes:
        budget: runs per search (one claim, one optimiser, one plant); a table by plant (then
            its plants are those it names).
        claims: the promises attacked (default: the domain's headline claims).
        plants: where the searches run (those a file that extends this one offers).
        population: runs per generation.
        duration: the runs' length [s] (None: the file's); claims whose window opens after it
            are n/a and not attacked.
    """

    budget: Runs | dict[PlantName, Runs]
    claims: tuple[str, ...] = ()
    plants: tuple[PlantName, ...] = Field(("ideal",), min_length=1)
    population: Annotated[int, Strict(), Field(ge=2, le=4096)] = 16
    duration: Positive | None = None

    def budgets(self) -> dict[str, int]:
        """Each plant's runs per search."""
        if isinstance(self.budget, dict):
            return dict(self.budget)
        return dict.fromkeys(self.plants, self.budget)


class Domain(Frozen):
    """The set a paper's promise is stated over: the starts, gains, paths and disturbances its
    theorem's hypotheses allow (``domain.py`` draws and searches it; the paper's own check of its
    hypotheses is its ``PaperKind.hypotheses``).

    Attributes:
        variables: the inputs, each a range of one scenario key.
        claims: the headline promises (claim ids) that hold for all of it: ``falsify``'s default.
        why: the theorem's quantifier, in the paper's words.
        min_separation: starts whose robots' positions are closer [m] are outside (bodies that
            start inside each other; the scale of the team's own bodies).
        within: starts whose robots' positions leave this annulus are outside.
        fragility: bench's ensemble of runs a relative 1e-9 around the shipped point (``run
            --fragility K``): how many.
        attack: how ``bench --suite attack`` attacks it (None: it does not).
    """

    variables: tuple[Variable, ...] = Field(min_length=1)
    claims: tuple[str, ...] = ()
    why: str = ""
    min_separation: NonNegative = 0.0
    within: Region | None = None
    fragility: Annotated[int, Strict(), Field(ge=2, le=256)] = 4
    attack: Attack | None = None

    def headline(self, ids: list[str]) -> list[str]:
        """The headline claims among a file's claim ``ids``: those ``claims`` names that the file
        has (a file that extends another with other claims inherits its domain), else all."""
        return [c for c in self.claims if c in ids] or list(ids)

    @model_validator(mode="after")
    def _variables(self) -> "Domain":
        names = set()
        for k, v in enumerate(self.variables):
            v.check(k)
            if v.name in names:
                raise ConfigError(f"domain.variables.{k}.name", f"{v.name!r} is named twice")
            names.add(v.name)
        return self


class ScenarioSpec(Frozen):
    """A named scenario, validated and frozen.

    Validated with ``context={"config": the paper's LawConfig model}``
    (``spec.load`` looks the paper up in the registry by ``law.kind``).
    """

    name: str
    title: str
    tags: tuple[str, ...] = ()
    plants: tuple[PlantName, ...] = Field(PLANTS, min_length=1)
    notes: str = ""
    paper: Paper
    run: Run
    robots: Robots
    task: Task | None = None
    law: SerializeAsAny[LawConfig]
    faults: Faults = Faults()
    claims: tuple[Claim, ...] = ()
    published: tuple[Published, ...] = ()
    degradation: Degradation | None = None
    domain: Domain | None = None
    source: str = Field(default="", exclude=True)

    @field_validator("law", mode="wrap")
    @classmethod
    def _paper_law(cls, value: Any, handler, info: ValidationInfo) -> LawConfig:
        config = (info.context or {}).get("config")
        if config is None:
            raise ValueError("no paper to validate the law with (use spec.load)")
        if isinstance(value, config):
            return value
        task, robots = info.data.get("task"), info.data.get("robots")
        if task is not None and robots is not None and isinstance(value, dict):
            mapping = (info.context or {}).get("task")
            if mapping is None:
                raise ConfigError("law.kind", f"law kind {value.get('kind')!r} takes no task")
            task.check(robots)
            value = mapping(task, value, robots)  # the law's own table, from the task
        return config.model_validate(value, context=info.context)

    @model_validator(mode="after")
    def _consistent(self) -> "ScenarioSpec":
        team = type(self.law).team
        if self.robots.team != team:
            key, what = {
                "arms": ("robots.models", "arms: give robots.models and robots.initial_q"),
                "track": ("robots.track", "robots on a track: give robots.track"),
            }.get(team, ("robots.models", "mobile robots, not arms"))
            if self.robots.team == "track" and team != "track":
                key = "robots.track"
            raise ConfigError(key, f"law kind {self.law.kind!r} drives {what}")
        self.law.check(self.robots, self.run)
        self.faults.check(self.robots.n, self.robots.team)
        if self.degradation is not None and self.degradation.plant not in self.plants:
            raise ConfigError(
                "degradation.plant", f"not one of the scenario's plants ({', '.join(self.plants)})"
            )
        draws = {*self.robots.seed_draws, *self.law.seed_draws, *self.faults.seed_draws}
        if self.run.trials > 1 and not draws:
            raise ConfigError(
                "run.trials", "this scenario draws nothing from its seed: its trials would be one"
            )
        for k, c in enumerate(self.claims):
            if c.after >= self.run.duration and c.check in ("below_after", "above_after"):
                raise ConfigError(
                    f"claims.{k}.after", "settling time is not before the end of the run"
                )
        return self
