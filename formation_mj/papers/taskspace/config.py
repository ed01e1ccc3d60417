"""Seed 004's ``[law]`` table: the estimators and arm law of §4, or Example 2's baseline."""

import math
from typing import Literal

import numpy as np
from pydantic import Field

from formation_mj.errors import ConfigError
from formation_mj.graph import FormationGraph, containment_weights
from formation_mj.leaders import CircularOrbit
from formation_mj.papers.taskspace.kernel import PROJECTION_LAYER
from formation_mj.papers.taskspace.law import without_master
from formation_mj.schema import (
    Count,
    Finite,
    Frozen,
    LawConfig,
    NonNegative,
    Positive,
    Robots,
    Run,
    Vec2,
    WeightedEdge,
    arm_dof,
    check_edges,
)


class MasterFailure(Frozen):
    """A master that stops sending at ``time``: its neighbours drop its edges (Corollary 2).

    Attributes:
        master: 1-based master index.
        time: when it falls silent [s].
    """

    master: Count
    time: NonNegative


class TaskspaceConfig(LawConfig):
    """Seed 004: task-space formation tracking of arms, masters behind a virtual leader, slaves
    behind the masters: estimators (9)-(10), (18)-(19) and law (12)-(14), (20)-(21); or the
    comparison law (24)-(25) of Example 2 (``variant = "baseline"``).

    Robots are 1-based, masters first (1..masters), slaves after.

    Attributes:
        variant: ``adaptive`` (the paper's law) or ``baseline`` (Example 2).
        controller: ``continuous``: the paper's continuous-time law. On the ideal plant it is
            integrated with (1b) by LSODA (the oracle); MuJoCo's loop holds each torque over a
            step, so on the mujoco plant it runs as the digital controller with its own period
            (``period = "adaptive"`` whatever the key says), the nearest a fixed-step simulator
            comes. ``digital``: each arm's digital controller at ``period``, on either plant.
            The signals are evaluated every ``run.control_period`` in either case.
        period: the digital controller's period: ``adaptive`` (each controller picks its own, the
            forward-Euler limits of (14b)-(14c) at its current regressors) or a fixed period [s]
            (a whole number of estimator steps, dividing ``run.control_period``).
        step_max, step_floor, step_safety: the adaptive period's longest and shortest steps [s]
            and the fraction of the stability limits it takes; a step the rule wants below the
            floor is taken at the floor and counted in the summary.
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
        theta_d0: initial dynamic estimates: ``zero`` (§4) or ``true`` (the arm's own base
            parameters, a remedy beyond the paper).
        theta_k_bounds: beyond the paper, project theta-hat_k onto [low, high] [m] (the paper has
            no projection, and its estimates may cross zero): an outward rate fades to zero across
            a layer of kernel.PROJECTION_LAYER inside each face; None: as written.
        redundancy_gain, redundancy_target: lambda_i = [0; gain (target - q_i2); 0] (3-link).
        redundancy_wrap: each 3-link arm aims at the representative target + 2 pi k nearest its
            initial q_i2 (false: the target as given).
        estimator_scheme, estimator_step: discretisation of the sgn estimators and its step [s].
        slave_reference: ``estimates`` ((18)) or ``measured`` (Remark 8).
        regressor_rates: ``reference`` Y_k(q, dq_r) ((14b)) or ``measured`` Y_k(q, dq) (Corollary 1).
        jdot_adaptation: dJ-hat/dt in (13b) includes the rate of theta-hat_k.
        failure: a master that falls silent (beyond the paper).
        rtol, atol: error control of the continuous closed-loop integrator.
        rhs_limit: right-hand sides per simulated second one arm's oracle solve may take before
            the run stops as stalled (a robot whose J-hat nears a rank loss makes LSODA grind;
            about 4,500 a second is typical): a flagged error, not hours of grinding.
    """

    kind: Literal["taskspace"]
    team = "arms"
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
    theta_d0: Literal["zero", "true"] = "zero"
    theta_k_bounds: tuple[Positive, Positive] | None = None
    redundancy_gain: NonNegative = 0.9
    redundancy_target: Finite = math.pi / 3
    redundancy_wrap: bool = True
    estimator_scheme: Literal["implicit", "explicit"] = "implicit"
    estimator_step: Positive = 0.001
    slave_reference: Literal["estimates", "measured"] = "estimates"
    regressor_rates: Literal["reference", "measured"] = "reference"
    jdot_adaptation: bool = True
    failure: MasterFailure | None = None
    period: Literal["adaptive"] | Positive = "adaptive"
    step_max: Positive = 0.001
    step_floor: Positive = 1e-7
    step_safety: Positive = 0.5
    rtol: Positive = 1e-6
    atol: Positive = 1e-8
    rhs_limit: Positive = 100_000.0

    def adjacency(self, n: int) -> np.ndarray:
        """(N, N) w_ij, 0-based (row i hears column j)."""
        a = np.zeros((n, n))
        for e in self.edges:
            a[e.to - 1, e.source - 1] = e.w
        return a

    def leader(self) -> CircularOrbit:
        """x_0(t) of the virtual leader."""
        return CircularOrbit(self.leader_center, self.leader_radius, self.leader_rate)

    def check(self, robots: Robots, run: Run) -> None:
        """The graph of Assumptions 1-2 and Lemma 1; the variant's gains; the estimator step
        against the control periods."""
        n, m = robots.n, self.masters
        if m >= n:
            raise ConfigError("law.masters", f"needs at least one slave (N = {n})")
        if len(self.pinning) != m:
            raise ConfigError("law.pinning", f"{len(self.pinning)} weights b_i for {m} masters")
        if len(self.offsets) != n:
            raise ConfigError("law.offsets", f"{len(self.offsets)} offsets for N = {n}")
        check_edges(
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
            raise ConfigError("law.edges", _no_containment(self.adjacency(n), m)) from None
        if self.failure is not None:
            if self.failure.master > m:
                raise ConfigError(
                    "law.failure.master", f"robot {self.failure.master} is not a master"
                )
            cut = without_master(self.adjacency(n), self.failure.master - 1)
            try:
                containment_weights(cut, m)
            except ValueError:
                raise ConfigError(
                    "law.failure.master", f"after the failure, {_no_containment(cut, m)}"
                ) from None
        for k, name in enumerate(robots.models):
            if name not in self.theta_k0:
                raise ConfigError("law.theta_k0", f"no initial estimate for {name} (robot {k + 1})")
            if len(self.theta_k0[name]) != arm_dof(name):
                raise ConfigError(
                    f"law.theta_k0.{name}",
                    f"{arm_dof(name)} link lengths, got {len(self.theta_k0[name])}",
                )
        if self.theta_k_bounds is not None:
            lo, hi = self.theta_k_bounds
            if hi - lo <= 2 * PROJECTION_LAYER:
                raise ConfigError(
                    "law.theta_k_bounds",
                    f"the box must be wider than its two {PROJECTION_LAYER} m layers (lower < upper)",
                )
            for name in sorted(set(robots.models)):
                if not all(lo <= v <= hi for v in self.theta_k0.get(name, (lo,))):
                    raise ConfigError(f"law.theta_k0.{name}", "outside law.theta_k_bounds")
        if self.variant == "baseline":
            for key in ("beta_constant", "k_mu"):
                if getattr(self, key) is None:
                    raise ConfigError(f"law.{key}", "required by the baseline (24)-(25)")
        elif self.gamma_beta is None:
            raise ConfigError("law.gamma_beta", "required by the adaptive gains (10), (19)")
        if self.step_safety >= 1:
            raise ConfigError("law.step_safety", "must be below 1 (a fraction of the limits)")
        if self.step_floor > self.step_max:
            raise ConfigError("law.step_floor", "above law.step_max")
        if self.period != "adaptive":
            if not _whole(self.period, self.estimator_step):
                raise ConfigError("law.period", "must be a whole number of law.estimator_step")
            for key, h in run.periods().items():
                if not _whole(h, self.period):
                    raise ConfigError(
                        "law.period", f"must divide {key} ({h} s) a whole number of times"
                    )
        for key, h in run.periods().items():
            if not _whole(h, self.estimator_step):
                raise ConfigError(
                    "law.estimator_step", f"must divide {key} ({h} s) a whole number of times"
                )


def _whole(h: float, step: float) -> bool:
    """Whether ``h`` is a whole number (at least one) of ``step``."""
    ratio = h / step
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) <= 1e-9 * ratio


def _no_containment(adjacency: np.ndarray, m: int) -> str:
    """Why -L3^-1 L2 does not exist (Lemma 1, Assumption 2), naming robots 1-based."""
    n = len(adjacency)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = adjacency
    aug[:m, n] = 1.0  # a super-root feeding every master
    cut = [i + 1 for i in FormationGraph(aug, leader=n).unreachable() if i >= m]
    names = ", ".join(f"R{i}" for i in cut)
    return f"slaves {names} hear no master, directly or through slaves (Assumption 2; L3 singular)"


CONFIG = TaskspaceConfig
