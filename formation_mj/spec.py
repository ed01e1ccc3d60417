"""Scenario files: TOML validated into a frozen ScenarioSpec.

Every error names the file and the dotted key, so the CLI can print one line and exit 2.
"""

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    field_validator,
    model_validator,
)

from formation_mj.errors import ScenarioError
from formation_mj.graph import FormationGraph, static_formation
from formation_mj.resources import data_dir

PlantName = Literal["ideal", "mujoco"]
# Strict: "2" or true is not a number here (a strict float still takes an integer).
Positive = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Count = Annotated[int, Strict(), Field(ge=1)]
Vec2 = tuple[Finite, Finite]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Paper(_Frozen):
    """Which paper, and which part of it, the scenario reproduces."""

    seed: str
    citation: str
    section: str


class Run(_Frozen):
    """Length, seed and sampling of a run.

    Attributes:
        duration: simulated time [s].
        seed: root of the seed tree.
        control_period: period of the digital controller [s]; on MuJoCo a whole multiple of the MJCF
            timestep.
        plant_periods: per-plant override of ``control_period`` [s].
        record_period: period of the stored trajectory [s] (metrics use every control step).
    """

    duration: Positive
    seed: Annotated[int, Strict(), Field(ge=0)] = 0
    control_period: Positive
    plant_periods: dict[PlantName, Positive] = {}
    record_period: Positive = 0.05

    def period(self, plant: str) -> float:
        """Control period [s] used on ``plant``."""
        return self.plant_periods.get(plant, self.control_period)


class RandomPlacement(_Frozen):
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
            raise _KeyError("robots.random.radius_min", "must be below radius_max")
        return self


class Robots(_Frozen):
    """The team: MJCF model and initial poses (mobile robots) or joint states (arms).

    Attributes:
        model: MJCF file name under ``mjcf/`` (without ``.xml``).
        models: one MJCF file name per robot, for a heterogeneous team of arms.
        initial_q: N rows of initial joint angles [rad], one per arm (with ``models``); or
        initial_poses: (N, 3) rows of x [m], y [m], theta [rad]; or
        random: positions drawn from the seed.
        initial_dq: N rows of initial joint rates [rad/s] (arms; default rest).
        jitter: std. dev. of a Gaussian perturbation of the initial poses drawn from the seed
            [m, m, rad]; 0 keeps them exact.
        front_point: distance of the controlled point ahead of a diff-drive robot's axle [m],
            for laws that command a planar velocity (the front-point mapping of seed 001, eq. (3)).
    """

    model: str = "diffdrive"
    models: tuple[str, ...] | None = Field(None, min_length=1)
    initial_q: tuple[tuple[Finite, ...], ...] | None = Field(None, min_length=1)
    initial_dq: tuple[tuple[Finite, ...], ...] | None = None
    initial_poses: tuple[tuple[Finite, Finite, Finite], ...] | None = Field(None, min_length=1)
    random: RandomPlacement | None = None
    jitter: NonNegative = 0.0
    front_point: Positive | None = None

    @property
    def n(self) -> int:
        """Number of robots."""
        if self.initial_q is not None:
            return len(self.initial_q)
        return len(self.initial_poses) if self.initial_poses is not None else self.random.count

    @property
    def arms(self) -> bool:
        """A team of arms (joint states), not of mobile robots (poses)."""
        return self.models is not None

    @field_validator("model")
    @classmethod
    def _model_exists(cls, v: str) -> str:
        if not (data_dir("mjcf") / f"{v}.xml").is_file():
            raise ValueError(f"no MJCF file mjcf/{v}.xml")
        return v

    @model_validator(mode="after")
    def _one_placement(self) -> "Robots":
        if self.models is not None:
            for k, name in enumerate(self.models):
                if not (data_dir("mjcf") / f"{name}.xml").is_file():
                    raise _KeyError(f"robots.models.{k}", f"no MJCF file mjcf/{name}.xml")
                if arm_dof(name) < 2:
                    raise _KeyError(
                        f"robots.models.{k}",
                        f"mjcf/{name}.xml is not an arm (hinges joint1, joint2, ...)",
                    )
            if self.initial_q is None or self.initial_poses is not None or self.random is not None:
                raise _KeyError("robots", "arms (models) take initial_q, not poses")
            if len(self.initial_q) != len(self.models):
                raise _KeyError(
                    "robots.initial_q", f"{len(self.initial_q)} rows for {len(self.models)} arms"
                )
            rows = self.initial_dq if self.initial_dq is not None else self.initial_q
            if len(rows) != len(self.models):
                raise _KeyError(
                    "robots.initial_dq", f"{len(rows)} rows for {len(self.models)} arms"
                )
            for key, table in (("initial_q", self.initial_q), ("initial_dq", rows)):
                for k, (row, name) in enumerate(zip(table, self.models, strict=True)):
                    if len(row) != arm_dof(name):
                        raise _KeyError(
                            f"robots.{key}.{k}",
                            f"{name} has {arm_dof(name)} joints, got {len(row)}",
                        )
            return self
        if self.initial_q is not None or self.initial_dq is not None:
            raise _KeyError("robots", "initial_q and initial_dq are for arms: give models")
        if (self.initial_poses is None) == (self.random is None):
            raise _KeyError("robots", "give exactly one of initial_poses and random")
        return self


class Edge(_Frozen):
    """Edge (R_j, R_i) of a formation graph: robot ``to`` receives from robot ``from``.

    Attributes:
        source: j, 1-based.
        to: i, 1-based.
        c: c_ji = R_i - R_j, desired position of i relative to j in the static formation [m].
    """

    source: Annotated[int, Strict(), Field(ge=1, alias="from")]
    to: Count
    c: Vec2


class TvfLaw(_Frozen):
    """Seed 001, laws (23)-(24): time-varying formation tracking with repulsive fields (21)-(22).

    Attributes:
        front_point: l, distance of alpha_i ahead of the wheel axle, eq. (2) [m].
        k_m: leader tracking gain, eq. (23) [1/s... m/s per tanh unit].
        k_f: followers' formation gain, eq. (24).
        d: minimum allowed distance between front points, eq. (20) [m].
        epsilon_factor: epsilon = epsilon_factor * (2 eta_hat / d); the paper uses 4.
        leader: index n of the leader robot, 1-based.
        edges: formation graph with labels c_ji.
        quadrifolium_amplitude: a in m(t) = a sin(2 w t) [cos w t, sin w t] (a lobe's length) [m].
        quadrifolium_period: 2 pi / w [s].
        mu_amplitude: mu(t) = 1 + mu_amplitude sin(w t).
    """

    kind: Literal["tvf"]
    front_point: Positive
    k_m: Positive
    k_f: Positive
    d: Positive
    epsilon_factor: NonNegative
    leader: Count
    edges: tuple[Edge, ...] = Field(min_length=1)
    quadrifolium_amplitude: Positive
    quadrifolium_period: Positive
    mu_amplitude: Annotated[float, Strict(), Field(ge=0, lt=1, allow_inf_nan=False)]

    def check(self, robots: Robots) -> None:
        """Consistency with the team: edges, spanning tree, labels, Remark 1, Assumption 2."""
        if robots.arms:
            raise _KeyError("robots.models", "seed 001's law drives wheeled robots, not arms")
        law, n = self, robots.n
        if law.leader > n:
            raise _KeyError("law.leader", f"robot {law.leader} does not exist (N = {n})")
        _check_edges(
            law.edges,
            n,
            lambda e: (
                (".to", "the leader receives no formation edge") if e.to == law.leader else None
            ),
        )
        graph = FormationGraph.from_edges(
            n, [(e.source - 1, e.to - 1) for e in law.edges], law.leader - 1
        )
        if missing := graph.unreachable():
            names = ", ".join(f"R{i + 1}" for i in missing)
            raise _KeyError(
                "law.edges", f"no spanning tree rooted at the leader: {names} unreachable"
            )
        shape = static_formation(graph, [(e.source - 1, e.to - 1, e.c) for e in law.edges])
        if shape is None:
            raise _KeyError(
                "law.edges", "labels c_ji contradict each other: no formation has them all"
            )
        gaps = np.linalg.norm(shape[:, None] - shape[None, :], axis=-1)[np.triu_indices(n, 1)]
        if n > 1 and (1 - law.mu_amplitude) * gaps.min() <= law.d:
            raise _KeyError(
                "law.d",
                f"must be below the smallest distance of the scaled formation "
                f"{(1 - law.mu_amplitude) * gaps.min():.3f} m (Remark 1)",
            )
        if robots.initial_poses is not None:
            gap = min_front_point_gap(np.array(robots.initial_poses), law.front_point)
            if gap < law.d:
                raise _KeyError(
                    "robots.initial_poses",
                    f"two front points start {gap:.3f} m apart, closer than d (Assumption 2)",
                )


class CircleLaw(_Frozen):
    """Seed 000: circular formation of anonymous robots, law (12)-(14) under a trigger.

    Attributes:
        target: p_0 [m].
        radius: r of the desired circle [m].
        phi: varphi of (12) [1/s].
        k_r: k_r of (12) [1/m^2].
        desired_angles: alpha*_i, one per robot [rad]; positive, summing to 2 pi (admissible).
        trigger: ``periodic`` (law (12) at every sample), ``event`` (trigger (23), neighbours'
            states received every sample) or ``self`` (next event predicted by (45), states sent
            only at the sender's events).
        sigma: sigma of (23), in (0, 1).
        rho: rho of (23) and (34), > 1.
        b: b of (34), > 0.
        a: a of condition (35), > 0.
        trigger_length_unit: the length unit [m] in which l_i enters e^{|l_i|} of (23), (34), (45).
            The exponent is not scale-free: a run scaled down from the paper's r = 100 keeps the
            paper's triggers only if l_i is measured in the paper's unit (0.01 m for r = 1 m).
    """

    kind: Literal["circle"]
    target: Vec2 = (0.0, 0.0)
    radius: Positive
    phi: Positive
    k_r: Positive
    desired_angles: tuple[Positive, ...] = Field(min_length=2)
    trigger: Literal["periodic", "event", "self"]
    sigma: Annotated[float, Strict(), Field(gt=0, lt=1, allow_inf_nan=False)] = 0.5
    rho: Annotated[float, Strict(), Field(gt=1, allow_inf_nan=False)] = 1.5
    b: Positive = 1.0
    a: Positive = 0.05
    trigger_length_unit: Positive = 1.0

    def check(self, robots: Robots) -> None:
        """N desired angles summing to 2 pi; condition (35) for every state."""
        if robots.arms:
            raise _KeyError("robots.models", "seed 000's law drives mobile robots, not arms")
        n = robots.n
        if len(self.desired_angles) != n:
            raise _KeyError("law.desired_angles", f"{len(self.desired_angles)} angles for N = {n}")
        total = sum(self.desired_angles)
        if not math.isclose(total, 2 * math.pi, rel_tol=1e-6):
            raise _KeyError("law.desired_angles", f"sum to {total:.6f}, not 2 pi (not admissible)")
        from formation_mj.laws.circle import left_null_vector, spacing_laplacian

        xi = left_null_vector(spacing_laplacian(np.array(self.desired_angles)))
        # (35): -xi_i + xi_i^2 / (2a) + (b + 1) / (b^3 M) > 0 for every M = min rho e^|l_i| >= rho;
        # the last term vanishes as |l_i| grows, so it must hold without it: xi_i > 2 a.
        if self.a >= xi.min() / 2:
            raise _KeyError("law.a", f"condition (35) needs a < min(xi_i) / 2 = {xi.min() / 2:.4g}")


class WeightedEdge(_Frozen):
    """Edge (j, i) of a communication graph: robot ``to`` hears robot ``from`` with weight w_ij."""

    source: Annotated[int, Strict(), Field(ge=1, alias="from")]
    to: Count
    w: Positive = 1.0


class MasterFailure(_Frozen):
    """A master that stops sending at ``time``: its neighbours drop its edges (Corollary 2).

    Attributes:
        master: 1-based master index.
        time: when it falls silent [s].
    """

    master: Count
    time: NonNegative


class TaskspaceLaw(_Frozen):
    """Seed 004: task-space formation tracking of arms, masters behind a virtual leader, slaves
    behind the masters: estimators (9)-(10), (18)-(19) and law (12)-(14), (20)-(21); or the
    comparison law (24)-(25) of Example 2 (``variant = "baseline"``).

    Robots are 1-based, masters first (1..masters), slaves after.

    Attributes:
        variant: ``adaptive`` (the paper's law) or ``baseline`` (Example 2).
        controller: ``continuous``: the law integrated with the plant, as the paper's; ``digital``:
            sampled at the control period with a zero-order hold.
        masters: m of Assumption 1.
        pinning: b_i of each master (the virtual leader's weights).
        edges: w_ij among robots.
        offsets: delta_i of the masters then eta_i of the slaves, one per robot [m].
        leader_center, leader_radius, leader_rate: x_0(t) = c + r [sin(w t); -cos(w t)].
        alpha_master, alpha_slave: alpha_1 of (12), alpha_2 of (20a) [1/s].
        gamma_beta: Gamma of (10) and (19), each layer (times I_2) (adaptive variant).
        beta_constant: constant beta_1, beta_2, beta_3 of (25) (baseline).
        k_mu: K_mu of (24), times I [N m] (baseline).
        boundary_layer: phi of sat(s / phi) standing in for sgn(s) of (24) [rad/s]; 0: sgn.
        K, gamma_k, gamma_d, gamma_mu: K_i, Gamma_ki, Gamma_di, Gamma_mui (times I).
        theta_k0: initial kinematic estimates theta-hat_k(0) per arm model [m].
        theta_k_bounds: beyond the paper, project theta-hat_k onto [low, high] [m] (the paper has
            no projection, and its estimates may cross zero); None: as written.
        redundancy_gain, redundancy_target: lambda_i = [0; gain (target - q_i2); 0] (3-link).
        redundancy_wrap: each 3-link arm aims at the representative target + 2 pi k nearest its
            initial q_i2 (false: the target as given).
        estimator_scheme, estimator_step: discretisation of the sgn estimators and its step [s].
        slave_reference: ``estimates`` ((18)) or ``measured`` (Remark 8).
        regressor_rates: ``reference`` Y_k(q, dq_r) ((14b)) or ``measured`` Y_k(q, dq) (Corollary 1).
        jdot_adaptation: dJ-hat/dt in (13b) includes the rate of theta-hat_k.
        disturbance_bound: elements of mu_i are drawn uniformly from [-bound, bound] [N m].
        failure: a master that falls silent (beyond the paper).
        rtol, atol: error control of the continuous closed-loop integrator.
    """

    kind: Literal["taskspace"]
    variant: Literal["adaptive", "baseline"] = "adaptive"
    controller: Literal["continuous", "digital"] = "continuous"
    masters: Count
    pinning: tuple[Positive, ...] = Field(min_length=1)
    edges: tuple[WeightedEdge, ...] = Field(min_length=1)
    offsets: tuple[Vec2, ...] = Field(min_length=1)
    leader_center: Vec2 = (1.0, -1.0)
    leader_radius: Positive = 1.0
    leader_rate: Positive = 0.2
    alpha_master: Positive
    alpha_slave: Positive
    gamma_beta: Positive | None = None
    beta_constant: tuple[Positive, Positive, Positive] | None = None
    k_mu: Positive | None = None
    boundary_layer: NonNegative = 0.0
    K: Positive
    gamma_k: Positive
    gamma_d: Positive
    gamma_mu: Positive
    theta_k0: dict[str, tuple[Positive, ...]]
    theta_k_bounds: tuple[Positive, Positive] | None = None
    redundancy_gain: NonNegative = 0.9
    redundancy_target: Finite = math.pi / 3
    redundancy_wrap: bool = True
    estimator_scheme: Literal["implicit", "explicit"] = "implicit"
    estimator_step: Positive = 0.001
    slave_reference: Literal["estimates", "measured"] = "estimates"
    regressor_rates: Literal["reference", "measured"] = "reference"
    jdot_adaptation: bool = True
    disturbance_bound: NonNegative = 1.0
    failure: MasterFailure | None = None
    rtol: Positive = 1e-6
    atol: Positive = 1e-8

    def adjacency(self, n: int) -> np.ndarray:
        """(N, N) w_ij, 0-based (row i hears column j)."""
        a = np.zeros((n, n))
        for e in self.edges:
            a[e.to - 1, e.source - 1] = e.w
        return a

    def check(self, robots: Robots) -> None:
        """A team of arms; the graph of Assumptions 1-2 and Lemma 1; the variant's gains."""
        from formation_mj.graph import containment_weights

        if not robots.arms:
            raise _KeyError(
                "robots.models", "seed 004's law drives arms: give models and initial_q"
            )
        n, m = robots.n, self.masters
        if m >= n:
            raise _KeyError("law.masters", f"needs at least one slave (N = {n})")
        if len(self.pinning) != m:
            raise _KeyError("law.pinning", f"{len(self.pinning)} weights b_i for {m} masters")
        if len(self.offsets) != n:
            raise _KeyError("law.offsets", f"{len(self.offsets)} offsets for N = {n}")
        _check_edges(
            self.edges,
            n,
            lambda e: (
                ("", "a master hears a slave (Lemma 1: L is block lower-triangular)")
                if e.to <= m < e.source
                else None
            ),
        )
        try:
            containment_weights(self.adjacency(n), m)
        except ValueError:
            raise _KeyError("law.edges", _no_containment(self.adjacency(n), m)) from None
        if self.failure is not None:
            if self.failure.master > m:
                raise _KeyError(
                    "law.failure.master", f"robot {self.failure.master} is not a master"
                )
            from formation_mj.laws.taskspace import without_master

            cut = without_master(self.adjacency(n), self.failure.master - 1)
            try:
                containment_weights(cut, m)
            except ValueError:
                raise _KeyError(
                    "law.failure.master", f"after the failure, {_no_containment(cut, m)}"
                ) from None
        for k, name in enumerate(robots.models):
            if name not in self.theta_k0:
                raise _KeyError("law.theta_k0", f"no initial estimate for {name} (robot {k + 1})")
            if len(self.theta_k0[name]) != arm_dof(name):
                raise _KeyError(
                    f"law.theta_k0.{name}",
                    f"{arm_dof(name)} link lengths, got {len(self.theta_k0[name])}",
                )
        if self.theta_k_bounds is not None:
            lo, hi = self.theta_k_bounds
            if lo >= hi:
                raise _KeyError("law.theta_k_bounds", "the lower bound must be below the upper")
            for name in sorted(set(robots.models)):
                if not all(lo <= v <= hi for v in self.theta_k0.get(name, (lo,))):
                    raise _KeyError(f"law.theta_k0.{name}", "outside law.theta_k_bounds")
        if self.variant == "baseline":
            for key in ("beta_constant", "k_mu"):
                if getattr(self, key) is None:
                    raise _KeyError(f"law.{key}", "required by the baseline (24)-(25)")
        elif self.gamma_beta is None:
            raise _KeyError("law.gamma_beta", "required by the adaptive gains (10), (19)")


Law = Annotated[TvfLaw | CircleLaw | TaskspaceLaw, Field(discriminator="kind")]


class Claim(_Frozen):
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


class Published(_Frozen):
    """A number the paper publishes, beside the metric it is compared with."""

    quantity: str
    paper: str
    metric: str


class ScenarioSpec(_Frozen):
    """A named scenario, validated and frozen."""

    name: str
    title: str
    tags: tuple[str, ...] = ()
    plants: tuple[PlantName, ...] = ("ideal", "mujoco")
    notes: str = ""
    paper: Paper
    run: Run
    robots: Robots
    law: Law
    claims: tuple[Claim, ...] = ()
    published: tuple[Published, ...] = ()
    source: str = Field(default="", exclude=True)

    @model_validator(mode="after")
    def _consistent(self) -> "ScenarioSpec":
        self.law.check(self.robots)
        for k, c in enumerate(self.claims):
            if c.after >= self.run.duration and c.check in ("below_after", "above_after"):
                raise _KeyError(
                    f"claims.{k}.after", "settling time is not before the end of the run"
                )
        if self.law.kind == "taskspace":
            for plant, h in {"": self.run.control_period, **self.run.plant_periods}.items():
                ratio = h / self.law.estimator_step
                if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                    key = f"run.plant_periods.{plant}" if plant else "run.control_period"
                    raise _KeyError(
                        "law.estimator_step", f"must divide {key} ({h} s) a whole number of times"
                    )
        if self.run.record_period < self.run.control_period:
            raise _KeyError("run.record_period", "shorter than run.control_period")
        for plant, h in {"": self.run.control_period, **self.run.plant_periods}.items():
            ratio = self.run.record_period / h
            if abs(ratio - round(ratio)) > 1e-9 * ratio:
                key = f"run.plant_periods.{plant}" if plant else "run.control_period"
                raise _KeyError(key, "run.record_period is not a whole multiple of it")
        return self


def min_front_point_gap(poses: np.ndarray, ell: float) -> float:
    """Smallest distance between the front points l ahead of (N, 3) poses [m] (inf for N = 1)."""
    th = poses[:, 2]
    alpha = poses[:, :2] + ell * np.stack([np.cos(th), np.sin(th)], 1)
    i, j = np.triu_indices(len(poses), 1)
    return float(np.linalg.norm(alpha[i] - alpha[j], axis=1).min()) if len(i) else math.inf


def _check_edges(edges, n: int, rule) -> None:
    """Endpoints among robots 1..n, no self-loops or duplicates, and a law's own ``rule``: an edge
    -> None, or (key suffix, message) for an edge the law forbids."""
    pairs = set()
    for k, e in enumerate(edges):
        for end, v in (("from", e.source), ("to", e.to)):
            if v > n:
                raise _KeyError(f"law.edges.{k}.{end}", f"robot {v} does not exist (N = {n})")
        if e.source == e.to:
            raise _KeyError(f"law.edges.{k}", "self-loop")
        if (bad := rule(e)) is not None:
            raise _KeyError(f"law.edges.{k}{bad[0]}", bad[1])
        if (e.source, e.to) in pairs:
            raise _KeyError(f"law.edges.{k}", "duplicate edge")
        pairs.add((e.source, e.to))


def _no_containment(adjacency: np.ndarray, m: int) -> str:
    """Why -L3^-1 L2 does not exist (Lemma 1, Assumption 2), naming robots 1-based."""
    n = len(adjacency)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = adjacency
    aug[:m, n] = 1.0  # a super-root feeding every master
    cut = [i + 1 for i in FormationGraph(aug, leader=n).unreachable() if i >= m]
    names = ", ".join(f"R{i}" for i in cut)
    return f"slaves {names} hear no master, directly or through slaves (Assumption 2; L3 singular)"


def arm_dof(name: str) -> int:
    """Number of hinge joints of an arm MJCF (``joint1``, ``joint2``, ...)."""
    import re

    text = (data_dir("mjcf") / f"{name}.xml").read_text(encoding="utf-8")
    return len(set(re.findall(r'<joint[^>]*name="(joint\d+)"', text)))


class _KeyError(ValueError):
    """Raised inside validators to name a precise key path."""

    def __init__(self, key: str, message: str) -> None:
        self.key, self.message = key, message
        super().__init__(message)


def scenario_dir() -> Path:
    """The built-in scenarios folder."""
    return data_dir("scenarios")


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.toml"))


def resolve(name_or_path: str) -> Path:
    """A built-in scenario name or a path to a TOML file -> the file's path."""
    p = Path(name_or_path)
    if p.suffix == ".toml":
        if not p.is_file():
            raise ScenarioError(str(p), "", "no such file")
        return p
    candidate = scenario_dir() / f"{name_or_path}.toml"
    if not candidate.is_file():
        raise ScenarioError(
            name_or_path, "", f"unknown scenario (known: {', '.join(builtin_names())})"
        )
    return candidate


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (dotted key, value); VALUE is read as a TOML value, else as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", text, "expected KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def _apply(raw: dict, key: str, value: Any, source: str) -> None:
    node: Any = raw
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and isinstance(node.get(part), dict | list):
            node = node[part]
        elif isinstance(node, dict) and part not in node:
            node = node.setdefault(part, {})  # unknown sections are rejected by validation
        else:
            raise ScenarioError(source, ".".join(parts[: depth + 1]), "is not a table")
    last = parts[-1]
    if isinstance(node, list):
        if not (last.isdigit() and int(last) < len(node)):
            raise ScenarioError(source, key, "index out of range")
        node[int(last)] = value
    else:
        node[last] = value


def load(name_or_path: str, overrides: tuple[str, ...] | list[str] = ()) -> ScenarioSpec:
    """Read, override and validate a scenario.

    Args:
        name_or_path: a built-in scenario name or a ``.toml`` path.
        overrides: ``KEY=VALUE`` strings applied before validation.

    Raises:
        ScenarioError: naming the file (and ``--set`` when an override is at fault) and the key.
    """
    path = resolve(name_or_path)
    source = str(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"not valid TOML ({exc})") from None
    overridden: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        _apply(raw, key, value, f"{source} (--set {text})")
        overridden[key] = text
    try:
        spec = ScenarioSpec.model_validate(raw)
    except ValidationError as exc:
        raise _scenario_error(exc, source, overridden) from None
    return spec.model_copy(update={"source": source})


def _scenario_error(exc: ValidationError, source: str, overridden: dict[str, str]) -> ScenarioError:
    err = exc.errors()[0]
    ctx_err = err.get("ctx", {}).get("error")
    if isinstance(ctx_err, _KeyError):
        key, message = ctx_err.key, ctx_err.message
    else:
        loc = [str(p) for p in err["loc"]]
        if loc[:1] == ["law"] and len(loc) > 1 and loc[1] in ("tvf", "circle", "taskspace"):
            del loc[1]  # the discriminator's tag is not a key of the file
        key = ".".join(loc) or "(top level)"
        message = {"extra_forbidden": "unknown key", "missing": "required key is missing"}.get(
            err["type"], err["msg"]
        )
    related = [
        t
        for k, t in overridden.items()
        if key == k or key.startswith(k + ".") or k.startswith(key + ".")
    ]
    # an override can break a check on another key (a leader beyond N): then name them all
    named = related or list(overridden.values())
    if named:
        source = f"{source} (" + ", ".join(f"--set {t}" for t in named) + ")"
    return ScenarioError(source, key, message)


def to_dict(spec: ScenarioSpec) -> dict:
    """JSON-ready dict of a spec (as it ran, overrides applied)."""
    return spec.model_dump(mode="json", by_alias=True)


def period_ratio(period: float, timestep: float, source: str, key: str) -> int:
    """Whole number of physics steps in one control period, or a ScenarioError."""
    ratio = period / timestep
    n = round(ratio)
    if n < 1 or not math.isclose(ratio, n, rel_tol=1e-9):
        raise ScenarioError(
            source, key, f"{period} s is not a whole multiple of the MJCF timestep {timestep} s"
        )
    return n
