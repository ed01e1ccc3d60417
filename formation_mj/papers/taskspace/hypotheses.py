"""Seed 004's hypotheses on a point of a domain, beyond its ``[law]`` table's own checks (which
refuse a graph against Assumptions 1-2 and Lemma 1, gains that are not positive, and initial
estimates of the wrong size or outside their projection's box).

- Theorems 2-3 take J_i(q_i) and J-hat_i(q_i) nonsingular (J-hat^-1, or J-hat^+ = J-hat^T
  (J-hat J-hat^T)^-1 for the redundant arms, in (12) and (20)). Along a run that cannot be checked
  before it; at the start it is: every arm's J and J-hat (at theta-hat_k(0)) must be at least
  ``DEXTERITY`` from a rank loss in normalised manipulability sqrt(det(J J^T)) over its largest
  value for those link lengths (|sin q_2| for a 2-link arm, J's and J-hat's alike).
- Example 2's comparison law (24)-(25) asks beta_1 > ||dx_0/dt||, beta_2 > ||d2x_0/dt2||,
  beta_3 > ||d3x_0/dt3|| and lambda_min(K_mu) >= sup ||mu_i|| (here at most disturbance_bound
  sqrt(p_i), each of the p_i elements within the bound).
"""

import math
from functools import cache

import numpy as np

# A start nearer a rank loss than this, in normalised manipulability, is outside: about 3 degrees
# from the folded or stretched posture of a 2-link arm (|sin q_2| = 0.05). A choice: the theorems
# ask nonsingularity along the whole run, and a start this close is one a small transient takes
# through the singular posture.
DEXTERITY = 0.05
# The grid over the joint angles (after the first) on which a 3-link arm's largest manipulability
# is found.
GRID = 361


def manipulability(q, lengths) -> np.ndarray:
    """sqrt(det(J J^T)) of a planar serial arm: x = sum_k l_k cos(q_1 + ... + q_k), y likewise
    with sin (``dynamics``' convention), at joint angles ``q`` (..., n) [rad], links ``lengths``
    (n,) [m] (true or estimated: J-hat is the same map at theta-hat_k)."""
    q = np.asarray(q, dtype=float)
    phi = np.cumsum(q, axis=-1)
    lengths = np.asarray(lengths, dtype=float)
    # column j of J: sum_{k >= j} l_k rot90(u_k), u_k = (cos phi_k, sin phi_k)
    dx = -np.flip(np.cumsum(np.flip(lengths * np.sin(phi), -1), -1), -1)
    dy = np.flip(np.cumsum(np.flip(lengths * np.cos(phi), -1), -1), -1)
    n = q.shape[-1]
    total = np.zeros(q.shape[:-1])
    for a in range(n):  # Cauchy-Binet: det(J J^T) = the sum of the squared 2 x 2 minors
        for b in range(a + 1, n):
            total = total + (dx[..., a] * dy[..., b] - dx[..., b] * dy[..., a]) ** 2
    return np.sqrt(total)


@cache
def largest(lengths: tuple[float, ...]) -> float:
    """The largest manipulability over all postures of an arm with these link lengths [m^2]."""
    if len(lengths) == 2:
        return lengths[0] * lengths[1]  # at q_2 = +-pi / 2
    axes = np.linspace(-math.pi, math.pi, GRID)
    rest = np.stack(np.meshgrid(*[axes] * (len(lengths) - 1), indexing="ij"), axis=-1)
    q = np.concatenate([np.zeros((*rest.shape[:-1], 1)), rest], axis=-1)  # q_1 moves nothing
    return float(manipulability(q, lengths).max())


def dexterity(q, lengths) -> float:
    """Normalised manipulability in [0, 1] at ``q``: 0 at a rank loss, 1 at the best posture."""
    lengths = tuple(float(v) for v in lengths)
    return float(manipulability(q, lengths)) / largest(lengths)


def check(spec, state) -> list[str]:
    """Why the point's start breaks the theorems' hypotheses (empty: it meets them)."""
    from formation_mj.dynamics import arm_model  # Pinocchio: the link lengths of the MJCF

    law, robots = spec.law, spec.robots
    q0, _ = state
    out = []
    for i, (name, q) in enumerate(zip(robots.models, q0, strict=True)):
        for what, lengths in (
            ("J", arm_model(name).link_lengths),
            ("J-hat", law.theta_k0[name]),
        ):
            if (d := dexterity(q, lengths)) < DEXTERITY:
                out.append(
                    f"R{i + 1} starts {d:.3g} from a singular {what} (normalised manipulability, "
                    f"below {DEXTERITY:g}; Theorems 2-3 take J and J-hat nonsingular)"
                )
    if law.variant == "baseline":
        leader = law.leader_radius * law.leader_rate ** np.arange(1, 4)
        for k, (beta, sup) in enumerate(zip(law.beta_constant, leader, strict=True)):
            if not beta > sup:
                out.append(
                    f"beta_{k + 1} = {beta:g} is not above sup ||d^{k + 1} x_0 / dt^{k + 1}|| = "
                    f"{sup:.4g} ((25))"
                )
        worst = (robots.disturbance_bound or 0.0) * math.sqrt(max(map(len, q0)))
        if not law.k_mu >= worst:
            out.append(
                f"K_mu = {law.k_mu:g} is below sup ||mu_i|| = {worst:.4g} (disturbance_bound "
                "sqrt(p_i)): (24) asks lambda_min(K_mu) >= it"
            )
    return out
