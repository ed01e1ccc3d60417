"""Seed 004: the steps at which the paper's law can be realised in discrete time.

Two measurements, each in this process:

1. ``estimators``: the sliding-mode estimators (9)-(10), (18)-(19) alone (they take nothing from the
   arms, Remark 6), forward Euler of sgn (``explicit``) at a ladder of steps, against the implicit
   scheme the scenarios use. The chattering band is the largest distance of any estimate from its
   consensus value (x_0 + delta_i, eta_i + sum_j gamma_j x-hat_j) over the last half of the run; it
   is compared with the scenario's ``positions-agree`` bound. The adaptive gains of (10) are printed
   too: under chattering they grow, and at coarse steps they escape.
2. ``digital``: the law as a fixed-period digital controller (``law.controller = "digital"``,
   ``law.period``) at a ladder of periods on both plants, reporting when and where it diverges.

    python benchmarks/seed004_steps.py [SCENARIO] [--duration S] [--digital-duration S]
"""

import argparse
import json
import time

import numpy as np

from formation_mj import spec
from formation_mj.errors import DivergenceError
from formation_mj.graph import containment_weights
from formation_mj.papers.taskspace.law import SlidingModeEstimators, formation_targets
from formation_mj.runner import run


def estimator_band(s, scheme: str, step: float, duration: float) -> dict:
    """Chattering band [m] of the position estimates over the second half of the run."""
    law, n = s.law, s.robots.n
    w = law.adjacency(n)
    est = SlidingModeEstimators(
        w, np.array(law.pinning), np.array(law.offsets), np.full(3, law.gamma_beta),
        np.zeros((n, 3)), scheme,
    )  # fmt: skip
    gamma = containment_weights(w, law.masters)
    leader = law.leader()
    steps = round(duration / step)
    band = 0.0
    start = time.perf_counter()
    with np.errstate(all="ignore"):
        for k in range(steps):
            est.step(k * step, step, leader)
            t = (k + 1) * step
            if t >= duration / 2:
                x0 = leader(t)[0]
                band = max(
                    band,
                    float(np.abs(est.x - formation_targets(est.x, x0, law.offsets, gamma)).max()),
                )
    return {
        "scheme": scheme,
        "step_s": step,
        "band_m": band if np.isfinite(band) and np.isfinite(est.beta).all() else float("inf"),
        "beta_max": [float(b) for b in np.max(est.beta, axis=0)],
        "wall_s": time.perf_counter() - start,
    }


def s_step(name: str) -> float:
    """The scenario's estimator step [s]."""
    return spec.load(name).law.estimator_step


def digital(name: str, plant: str, period: float, duration: float) -> dict:
    """Run the law as a digital controller at a fixed ``period`` (update-then-apply, the
    torque held over each period); the time and robot of a divergence, or the end."""
    s = spec.load(
        name,
        [
            "law.controller=digital",
            f"law.period={period}",
            f"law.estimator_step={min(period, s_step(name))}",
        ],
    )
    start = time.perf_counter()
    try:
        r = run(s, plant, duration=duration)
        outcome = f"ran {r.sim_time_s:g} s"
    except DivergenceError as exc:
        outcome = str(exc)
    return {
        "plant": plant,
        "period_s": period,
        "outcome": outcome,
        "wall_s": time.perf_counter() - start,
    }


def main() -> None:
    """Print a JSON line per measurement and a short table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="taskspace-case-a")
    ap.add_argument("--duration", type=float, default=6.0, help="estimator run length [s]")
    ap.add_argument("--digital-duration", type=float, default=1.0, help="digital run length [s]")
    ap.add_argument(
        "--steps", type=float, nargs="*", default=[1e-3, 3e-4, 1e-4, 3e-5, 1e-5], help="[s]"
    )
    ap.add_argument("--digital-only", action="store_true", help="skip the estimator ladder")
    args = ap.parse_args()
    s = spec.load(args.scenario)
    bound = next(c.bound for c in s.claims if c.id == "positions-agree")
    rows = [] if args.digital_only else [estimator_band(s, "implicit", 1e-3, args.duration)]
    rows += (
        []
        if args.digital_only
        else [estimator_band(s, "explicit", h, args.duration) for h in args.steps]
    )
    for row in rows:
        print(json.dumps(row))
    if rows:
        print(
            f"\n{args.scenario}: position-estimate band over [{args.duration / 2:g}, {args.duration:g}] s"
        )
        print(
            f"{'scheme':9s} {'step [s]':>9s} {'band [m]':>10s}  beta_1..3 (max)        vs bound {bound:g} m"
        )
        for row in rows:
            ok = "below" if row["band_m"] <= bound else "ABOVE"
            print(f"{row['scheme']:9s} {row['step_s']:9.0e} {row['band_m']:10.3g}  "
                  f"{' '.join(f'{b:8.3g}' for b in row['beta_max'])}   {ok}")  # fmt: skip
        coarse = [r["step_s"] for r in rows if r["scheme"] == "explicit" and r["band_m"] <= bound]
        print(f"largest explicit step below the bound: {max(coarse) if coarse else 'none'}")
    print()
    for plant in s.plants:
        for period in (0.01, 0.001, 0.0001):
            row = digital(args.scenario, plant, period, args.digital_duration)
            print(json.dumps(row))


if __name__ == "__main__":
    main()
