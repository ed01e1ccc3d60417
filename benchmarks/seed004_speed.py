"""Seed 004's cost per simulated second, and where a period goes, against bare MuJoCo and Pinocchio.

For each robot of a scenario, in this process and one after another (so the ratios share the
machine's state): the digital controller in MuJoCo's loop (``loop.run_arm`` on the mujoco plant)
and the LSODA oracle (``loop.integrate_closed_loop`` on the ideal plant) over ``--duration``
simulated seconds; their periods / right-hand sides and wall seconds; beside them the bare cost of
one ``mj_step1`` + ``mj_step2`` on the arm's own model called from compiled code (as the
controller's loop calls it), and the rate of the closed loop's periods over the bare steps.

    python benchmarks/seed004_speed.py [SCENARIO] [--duration S] [--robots 1,4]
"""

import argparse
import json
import time

import numba
import numpy as np

from formation_mj import spec
from formation_mj.papers.taskspace import loop
from formation_mj.plants import capi
from formation_mj.runner import setup


def per_call(fn, repeats: int = 20000) -> float:
    """Median over five batches of the wall seconds of one call of ``fn``."""
    fn()
    times = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        times.append((time.perf_counter() - start) / repeats)
    return float(np.median(times))


@numba.njit(cache=True)
def _split_steps(arm, steps: int, h: float) -> None:
    """``steps`` bare split steps of a MuJoCo arm (``MujocoViews``), no law, from compiled code."""
    for _ in range(steps):
        capi.mj_step1(arm.model, arm.data)
        arm.timestep[0] = h
        capi.mj_step2(arm.model, arm.data)


def bare(stepper, steps: int = 200_000) -> float:
    """Wall seconds of one bare mj_step1 + mj_step2 on robot i's own model, called from compiled
    code as the digital controller calls it (best of three), at a 1 us step from its start."""
    views = stepper.views()
    _split_steps(views, 10, 1e-6)
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        _split_steps(views, steps, 1e-6)
        best = min(best, (time.perf_counter() - start) / steps)
    return best


def main() -> None:
    """Print one JSON object: per robot, both loops' work and wall time, and the ratios."""
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default="taskspace-case-a")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--robots", default="", help="1-based robots, comma-separated (default: all)")
    args = ap.parse_args()
    s = spec.load(args.scenario)
    chosen = [int(r) - 1 for r in args.robots.split(",") if r] or range(s.robots.n)
    t_eval = np.arange(0.0, args.duration + 1e-9, s.run.control_period)
    mj_law, mj_plant = setup(s, "mujoco", s.run.seed)
    id_law, id_plant = setup(s, "ideal", s.run.seed)
    for law in (mj_law, id_law):
        law.estimate(t_eval[-1] + law.period)
    loop.run_arm(0, mj_law, mj_plant.stepper(0), t_eval[:2], mj_law.timing)  # compile, load
    loop.integrate_closed_loop(0, id_law, id_plant.dynamics(0), t_eval[:2],
                               loop.Tolerance(s.law.rtol, s.law.atol))  # fmt: skip
    rows, totals = [], {"mujoco_s": 0.0, "ideal_s": 0.0}
    tol = loop.Tolerance(s.law.rtol, s.law.atol)
    for i in chosen:
        start = time.perf_counter()
        _, _, done = loop.run_arm(i, mj_law, mj_plant.stepper(i), t_eval, mj_law.timing)
        mj_wall = time.perf_counter() - start
        start = time.perf_counter()
        _, nfev = loop.integrate_closed_loop(i, id_law, id_plant.dynamics(i), t_eval, tol)
        id_wall = time.perf_counter() - start
        raw = bare(mj_plant.stepper(i))
        totals["mujoco_s"] += mj_wall
        totals["ideal_s"] += id_wall
        rows.append({
            "robot": f"R{i + 1}",
            "mujoco": {"periods": done.steps, "wall_s": round(mj_wall, 2),
                       "us_per_period": round(mj_wall / done.steps * 1e6, 1),
                       "rate_over_bare_mj_step": round(raw / (mj_wall / done.steps), 3),
                       "shortest_period_s": done.smallest, "at_s": done.smallest_at,
                       "floored": done.floored},
            "ideal": {"rhs": nfev, "wall_s": round(id_wall, 2),
                      "us_per_rhs": round(id_wall / nfev * 1e6, 1)},
            "bare_mj_step1+2_us": round(raw * 1e6, 2),
        })  # fmt: skip
        print(json.dumps(rows[-1]), flush=True)
    periods_all = sum(r["mujoco"]["periods"] for r in rows)
    bare_all = sum(r["mujoco"]["periods"] * r["bare_mj_step1+2_us"] * 1e-6 for r in rows)
    print(json.dumps({
        "scenario": s.name, "duration_s": args.duration, "robots": len(rows),
        "totals_s": {k: round(v, 1) for k, v in totals.items()},
        "mujoco_rate_over_bare": round(bare_all / totals["mujoco_s"], 3),
        "mujoco_periods": periods_all,
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
