"""Seed 001's hypotheses on a point of a domain, beyond its ``[law]`` table's own checks (which
refuse k_m, k_f <= 0 (Theorem 1), a graph without a spanning tree rooted at the leader
(Assumption 1), a d not below the scaled formation's smallest distance (Remark 1), mu(t) <= 0, and
given poses whose front points start closer than d (Assumption 2, before any jitter))."""

import numpy as np

from formation_mj.geometry import front_points


def check(spec, poses: np.ndarray) -> list[str]:
    """Front points that start closer than d (Assumption 2, on the poses the run starts from:
    a jittered team's draws too), and a field gain below Theorems 3-5's bound: epsilon > eta_hat / d
    for two agents (Theorem 3), epsilon > 2 eta_hat / d for three or more (Theorems 4-5); the law
    sets epsilon = epsilon_factor * 2 eta_hat / d."""
    law = spec.law
    poses = np.asarray(poses, dtype=float)
    alpha = front_points(poses, law.front_point)
    out = []
    n = len(alpha)
    for i in range(n):
        for j in range(i + 1, n):
            gap = float(np.hypot(*(alpha[i] - alpha[j])))
            if gap < law.d:
                out.append(
                    f"the front points of R{i + 1} and R{j + 1} start {gap:.4g} m apart, closer "
                    f"than d = {law.d:g} m (Assumption 2)"
                )
    need, theorem = (0.5, "Theorem 3") if n == 2 else (1.0, "Theorems 4-5")
    if n > 1 and law.epsilon_factor <= need:
        out.append(
            f"law.epsilon_factor = {law.epsilon_factor:g}: {theorem} need epsilon > "
            f"{2 * need:g} eta_hat / d, a factor above {need:g}"
        )
    return out
