"""Seed 000's ``[law]`` table: law (12)-(14) under a periodic, event or self trigger."""

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, Strict

from formation_mj.errors import ConfigError
from formation_mj.papers.circle.law import left_null_vector, spacing_laplacian
from formation_mj.schema import MAGNITUDE, Fraction, LawConfig, Positive, Robots, Run, Vec2


class CircleConfig(LawConfig):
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
    sigma: Fraction = 0.5
    rho: Annotated[float, Strict(), Field(gt=1, le=MAGNITUDE, allow_inf_nan=False)] = 1.5
    b: Positive = 1.0
    a: Positive = 0.05
    trigger_length_unit: Positive = 1.0

    def check(self, robots: Robots, run: Run) -> None:
        """N desired angles summing to 2 pi; condition (35) for every state."""
        n = robots.n
        if len(self.desired_angles) != n:
            raise ConfigError(
                "law.desired_angles", f"{len(self.desired_angles)} angles for N = {n}"
            )
        total = sum(self.desired_angles)
        if not math.isclose(total, 2 * math.pi, rel_tol=1e-6):
            raise ConfigError(
                "law.desired_angles", f"sum to {total:.6f}, not 2 pi (not admissible)"
            )
        xi = left_null_vector(spacing_laplacian(np.array(self.desired_angles)))
        # (35): -xi_i + xi_i^2 / (2a) + (b + 1) / (b^3 M) > 0 for every M = min rho e^|l_i| >= rho;
        # the last term vanishes as |l_i| grows, so it must hold without it: xi_i > 2 a.
        if self.a >= xi.min() / 2:
            raise ConfigError(
                "law.a", f"condition (35) needs a < min(xi_i) / 2 = {xi.min() / 2:.4g}"
            )


CONFIG = CircleConfig
