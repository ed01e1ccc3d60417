"""Seed 000 as a PaperKind: its law built from the ``[law]`` table, its robots labelled by §II.B."""

import numpy as np

from formation_mj.geometry import front_points
from formation_mj.kinds import PaperKind
from formation_mj.papers.circle import hypotheses, metrics
from formation_mj.papers.circle.config import CircleConfig
from formation_mj.papers.circle.law import CircleFormation, CircleParams, label_anonymous
from formation_mj.papers.circle.report import tables
from formation_mj.schema import Robots


def build(law: CircleConfig, robots: Robots, period: float, rng: np.random.Generator):
    """Law (14) on the scenario's schedule, sampled at ``period`` [s]; ``rng`` drives packet loss."""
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


def arrange(law: CircleConfig, robots: Robots, poses: np.ndarray, rng: np.random.Generator):
    """The anonymous robots in the order the rules of §II.B label them, from the initial positions
    of the points the law controls (the pucks, or the front points of wheeled robots)."""
    points = poses[:, :2]
    if robots.model != "point" and robots.front_point is not None:
        points = front_points(poses, robots.front_point)
    return poses[label_anonymous(points, np.array(law.target), rng)]


KIND = PaperKind(
    name="circle",
    config=CircleConfig,
    build=build,
    arrange=arrange,
    signals=metrics.signals,
    metrics=(metrics.counts, metrics.convergence),
    constants=("norm_Ld", "norm_Upsilon_Ld", "xi_min", "tau_max_s"),
    points="positions",
    figures="formation_mj.papers.circle.figures",
    rerun="formation_mj.papers.circle.rerun",
    report_rows=(
        ("||L_d^T||, ||Upsilon L_d^T|| of (23), (45)", ("norm_Ld", "norm_Upsilon_Ld")),
        ("longest self-triggered interval (45) at l_i = 0 [s]", ("tau_max_s",)),
        ("samples where e^|l_i| zeroed a threshold", ("threshold_underflow",)),
        (
            "no-zeno margin [s]; intervals whose bound exceeds h; below it",
            ("zeno_margin_s", "zeno_informative_events", "zeno_violations"),
        ),
        (
            "the same over robot m's intervals (Theorem 1's scope)",
            ("zeno_margin_m_s", "zeno_informative_m_events", "zeno_violations_m"),
        ),
    ),
    report_tables=tables,
    hypotheses=hypotheses.check,
    batched=True,
)
