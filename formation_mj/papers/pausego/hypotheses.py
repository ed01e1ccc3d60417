"""Seed 003's Propositions 1-2: their three hypotheses, on a run's initial phases (the metric
``hypotheses_hold``) and on a point of a domain (``check``), beyond the ``[law]`` table's own checks
(N >= 3, a period of p steps, omega_ref + c < pi).

1. |Theta_ij(0)| in [min{4 phi_max + 2 omega_ref + 2 c, phi_v}, pi] for every pair i != j;
2. 2 (omega_ref + c) < phi_v;
3. omega_ref > 0 and 0 < c < epsilon / (N - 1).
"""

import math

import numpy as np

from formation_mj.papers.pausego.law import phase_distance, uncertainty

# Relative slack of hypothesis 3's bound where it is taken closed (c = epsilon / (N - 1) allowed):
# above the rounding of a value read back from a file, and of bench's 1e-9 fragility moves.
CLOSED = 1e-6


def violations(theta0, n: int, omega_ref: float, c: float, epsilon: float, phi_v: float,
               phi_max: float, closed: bool = False) -> list[str]:  # fmt: skip
    """Which of the Propositions' hypotheses the initial phases ``theta0`` (N,) [rad] and the gains
    break (empty: all hold).

    Args:
        n: N, the team's size; phi_v, phi_max: the visibility cone and the reading's uncertainty
            (below (5)) [rad].
        closed: take hypothesis 3 as c <= epsilon / (N - 1): §3.3 runs the paper's experiment at
            c = 0.2 = 0.4 / 2, "allowing to fulfill the hypothesis of Propositions 1 and 2".
    """
    out = []
    theta0 = np.asarray(theta0, dtype=float)
    lower = min(4 * phi_max + 2 * omega_ref + 2 * c, phi_v)
    gap = np.mod(theta0[:, None] - theta0[None, :], 2 * math.pi)
    pairs = np.minimum(gap, 2 * math.pi - gap)  # |rem(theta_i - theta_j)| of §2.1
    pairs[np.diag_indices(len(theta0))] = math.pi
    if (closest := float(pairs.min())) < lower:
        i, j = np.unravel_index(pairs.argmin(), pairs.shape)
        out.append(
            f"hypothesis 1: R{i + 1} and R{j + 1} start {closest:.4g} rad apart, below "
            f"min(4 phi_max + 2 omega_ref + 2 c, phi_v) = {lower:.4g} rad"
        )
    if not 2 * (omega_ref + c) < phi_v:
        out.append(
            f"hypothesis 2: 2 (omega_ref + c) = {2 * (omega_ref + c):.4g} rad is not below "
            f"phi_v = {phi_v:.4g} rad"
        )
    bound = epsilon / (n - 1)
    inside = c <= bound * (1 + CLOSED) if closed else c < bound
    if not (omega_ref > 0 and c > 0 and inside):
        out.append(
            f"hypothesis 3: c = {c:g} rad is not in (0, epsilon / (N - 1) = {bound:.4g}"
            f"{']' if closed else ')'} (or omega_ref = {omega_ref:g} is not positive)"
        )
    return out


def check(spec, phases: np.ndarray) -> list[str]:
    """The hypotheses at a domain's point: its initial phases (N,) [rad], its gains and the
    sonar's r_v and delta_max; hypothesis 3 closed (§3.3's own c sits on its bound)."""
    track, law = spec.robots.track, spec.law
    phi_v = phase_distance(track.sonar.range, track.radius)
    phi_max = uncertainty(track.radius, track.sonar.range, track.sonar.noise)
    return violations(
        phases, track.count, law.omega_ref, law.c, law.epsilon, phi_v, phi_max, closed=True
    )
