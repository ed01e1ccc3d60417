"""Seed 002's hypotheses on a point of a domain, beyond its ``[law]`` table's own checks (which
refuse a gain that is not positive, k2 < 0, offsets whose centroid is not (0, 0) (3.6) and a graph
with no spanning tree rooted at the leader).

The dissertation states no theorem (its text stops before §3.9); these are the conditions of the
reconstruction, ``shared/notes/seed-002-observer-law.md``:

- the leader's angular velocity is persistently exciting where a claim judges the lateral error
  z_3 (a straight line is not, and then z_3 is not driven to zero);
- every eigenvalue lambda of H = L + B makes s^2 + k1 lambda s + omega_0^2 (1 + k2 lambda) Hurwitz
  (automatic on an undirected graph with positive gains; a condition on a directed one) where a
  claim judges the (z_2, z_3) errors of a persistently exciting leader (on a line the polynomial
  is s (s + k1 lambda): z_2's root is stable, z_3's is the zero the first condition is about);
- beyond the note, a condition of the sampled law this benchmark runs: the observers' Euler step
  over the control period is stable, |1 - h k_zeta lambda| < 1 for every eigenvalue of L + mu B.
"""

from formation_mj.papers.observer.reference import turn_rate
from formation_mj.papers.observer.spectrum import predict

# Claim signals that judge z_3, the part only a persistently exciting omega_0 drives to zero (a
# shared task's place, formation and tracking errors among them: tasks.py).
LATERAL = frozenset(
    {"formation_error", "centroid_error", "tracking_error", "lateral_error"}
    | {"task_place_error", "task_formation_error", "task_tracking_error"}
)
# Claim signals that judge the (z_2, z_3) errors, whose linearisation the Hurwitz condition is.
CHAINED = LATERAL | {"along_error"}


def check(spec, poses) -> list[str]:
    """Why the point breaks the reconstruction's conditions (empty: it meets them), for the
    claims its ``[domain]`` names (every claim of the file where it names none)."""
    law, n = spec.law, spec.robots.n
    claims = {c.id: c for c in spec.claims}
    ids = spec.domain.claims or tuple(claims)
    judged = {claims[k].signal for k in ids}
    a, b = law.graph(n)
    period = max(spec.run.periods().values())
    omega0 = turn_rate(law.leader)
    p = predict(a, b, law.k_omega, law.k_zeta, law.mu, law.k1, law.k2, omega0, period)
    out = []
    if law.leader.path == "line":  # s^2 + k1 lambda s: z_2's root -k1 lambda, z_3's root 0
        if judged & LATERAL:
            out.append(
                "the leader's omega_0 = 0 is not persistently exciting (a line), and the claims "
                "judge the lateral error z_3 it leaves (the note's condition)"
            )
    elif judged & CHAINED and p["rate_z23"] <= 0:
        out.append(
            "s^2 + k1 lambda s + omega_0^2 (1 + k2 lambda) is not Hurwitz for every eigenvalue "
            f"lambda of L + B (largest real root part {-p['rate_z23']:.4g} 1/s; the note's "
            "condition)"
        )
    if not p["observer_sampled_stable"]:
        out.append(
            f"the observers' Euler step over h = {period:g} s is unstable: |1 - h k_zeta lambda| "
            f">= 1 for an eigenvalue lambda of L + mu B (k_zeta = {law.k_zeta:g})"
        )
    return out
