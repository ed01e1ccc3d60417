"""One module per paper; ``build`` makes the law a scenario names, ``arrange`` orders its robots."""

import numpy as np

from formation_mj.dynamics import ArmModel
from formation_mj.errors import ScenarioError
from formation_mj.laws.circle import CircleFormation, CircleParams, label_anonymous
from formation_mj.laws.taskspace import (
    CircleLeader,
    TaskspaceLaw,
    TaskspaceParams,
    nearest_target,
)
from formation_mj.laws.tvf import TvfLaw, TvfParams
from formation_mj.spec import ScenarioSpec, min_front_point_gap


def build(
    spec: ScenarioSpec, period: float, rng: np.random.Generator
) -> TvfLaw | CircleFormation | TaskspaceLaw:
    """A fresh law (laws may keep state across samples) for one run.

    Args:
        spec: the scenario.
        period: sampling period h of the law [s].
        rng: the seed tree's ``network`` stream (packet loss).
    """
    law = spec.law
    if law.kind == "tvf":
        return TvfLaw(TvfParams.from_spec(law, spec.robots.n))
    if law.kind == "taskspace":
        return TaskspaceLaw(taskspace_params(spec), period)
    params = CircleParams(
        target=np.array(law.target),
        radius=law.radius,
        phi=law.phi,
        k_r=law.k_r,
        alpha_star=np.array(law.desired_angles),
        sigma=law.sigma,
        rho=law.rho,
        b=law.b,
        length_unit=law.trigger_length_unit,
    )
    return CircleFormation(params, law.trigger, period, rng)


def arrange(spec: ScenarioSpec, poses: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Robots in the order the law labels them.

    Seed 000's robots are anonymous: labels come from the initial positions of the controlled
    points by the rules of §II.B. Seed 001 names its robots in the scenario file.
    """
    if spec.law.kind == "taskspace":
        return poses  # arms: joint states, no poses to order
    if spec.law.kind == "tvf":
        if min_front_point_gap(poses, spec.law.front_point) < spec.law.d:
            raise ScenarioError(
                spec.source,
                "robots.jitter",
                "this seed's jitter puts two front points closer than d (Assumption 2)",
            )
        return poses
    points = poses[:, :2]
    if spec.robots.model != "point":
        ell = spec.robots.front_point
        points = points + ell * np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], 1)
    return poses[label_anonymous(points, np.array(spec.law.target), rng)]


def arm_models(names: tuple[str, ...]) -> tuple[ArmModel, ...]:
    """One ArmModel per robot, robots of one kind sharing an instance."""
    cache: dict[str, ArmModel] = {}
    for name in names:
        if name not in cache:
            cache[name] = ArmModel(name)
    return tuple(cache[name] for name in names)


def taskspace_params(spec: ScenarioSpec) -> TaskspaceParams:
    """Seed 004's law from a validated scenario (1-based there, 0-based here)."""
    law, robots = spec.law, spec.robots
    n, m = robots.n, law.masters
    arms = arm_models(robots.models)
    baseline = law.variant == "baseline"
    alpha = np.where(np.arange(n) < m, law.alpha_master, law.alpha_slave)
    beta0 = np.tile(law.beta_constant, (n, 1)) if baseline else np.zeros((n, 3))  # beta(0) = 0, §4
    controllers = tuple(
        {
            "alpha": float(alpha[i]),
            "K": law.K,
            "gamma_k": law.gamma_k,
            "gamma_d": law.gamma_d,
            "gamma_mu": law.gamma_mu,
            "theta_k": np.array(law.theta_k0[name], dtype=float),
            "redundancy_gain": law.redundancy_gain if arm.n > 2 else 0.0,
            "redundancy_target": nearest_target(law.redundancy_target, robots.initial_q[i][1])
            if law.redundancy_wrap and arm.n > 2
            else law.redundancy_target,
            "k_mu": law.k_mu if baseline else 0.0,
            "boundary_layer": law.boundary_layer,
            "regressor_rates": law.regressor_rates,
            "jdot_adaptation": law.jdot_adaptation,
            "theta_k_bounds": law.theta_k_bounds,
        }
        for i, (name, arm) in enumerate(zip(robots.models, arms, strict=True))
    )
    return TaskspaceParams(
        arms=arms,
        masters=m,
        adjacency=law.adjacency(n),
        pinning=np.array(law.pinning, dtype=float),
        offsets=np.array(law.offsets, dtype=float),
        leader=CircleLeader(law.leader_center, law.leader_radius, law.leader_rate),
        alpha=alpha,
        gamma_beta=None if baseline else np.full(3, law.gamma_beta),
        beta0=beta0,
        controllers=controllers,
        scheme=law.estimator_scheme,
        estimator_step=law.estimator_step,
        measured_masters=law.slave_reference == "measured",
        failure=None if law.failure is None else (law.failure.master - 1, law.failure.time),
        continuous=law.controller == "continuous",
        rtol=law.rtol,
        atol=law.atol,
    )
