"""One module per paper; ``build`` makes the law a scenario names, ``arrange`` orders its robots."""

import numpy as np

from formation_mj.errors import ScenarioError
from formation_mj.laws.circle import CircleFormation, CircleParams, label_anonymous
from formation_mj.laws.tvf import TvfLaw, TvfParams
from formation_mj.spec import ScenarioSpec, min_front_point_gap


def build(spec: ScenarioSpec, period: float, rng: np.random.Generator) -> TvfLaw | CircleFormation:
    """A fresh law (laws may keep state across samples) for one run.

    Args:
        spec: the scenario.
        period: sampling period h of the law [s].
        rng: the seed tree's ``network`` stream (packet loss).
    """
    law = spec.law
    if law.kind == "tvf":
        return TvfLaw(TvfParams.from_spec(law, spec.robots.n))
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
