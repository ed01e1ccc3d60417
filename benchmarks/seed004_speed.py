"""Seed 004's cost per simulated second, and where a period goes, against bare MuJoCo and Pinocchio.

For each robot of a scenario, in this process and one after another (so the ratios share the
machine's state): the digital controller in MuJoCo's loop (``loop.run_arm`` on the mujoco plant)
and the LSODA oracle (``loop.integrate_closed_loop`` on the ideal plant) over ``--duration``
simulated seconds; their periods / right-hand sides and wall seconds; beside them the bare cost of
one ``mj_step1`` + ``mj_step2`` on the arm's own model and of one Pinocchio ``aba``. Then the
pieces of one period at a state of the run (read, compiled law, Pinocchio's Y_d, update, step),
each timed alone.

    python benchmarks/seed004_speed.py [SCENARIO] [--duration S] [--robots 1,4]
"""

import argparse
import json
import time

import mujoco
import numpy as np

from formation_mj import spec
from formation_mj.papers.taskspace import kernel, loop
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


def bare(stepper) -> dict:
    """One split MuJoCo step (mj_step1 + mj_step2) on robot i's own model [s]."""
    m, d = stepper.model, stepper.data
    saved = d.qpos.copy(), d.qvel.copy(), d.time
    m.opt.timestep = 1e-4

    def split():
        mujoco.mj_step1(m, d)
        mujoco.mj_step2(m, d)

    out = {"mj_step1+2_s": per_call(split)}
    d.qpos[:], d.qvel[:], d.time = *saved[:2], saved[2]
    return out


def pieces(law, plant, i: int, t: float) -> dict:
    """The parts of one period of robot i at its initial state and time t, each timed alone [s]."""
    c = law.controllers[i]
    arm = plant.stepper(i)
    q, dq, x, dx = arm.read()
    theta_k, theta_d, mu = c.theta_k.copy(), c.theta_d.copy(), c.mu.copy()
    grid, t0, step = law.estimator_table

    def at():
        return kernel.at(grid, t0, step, i, t, q, dq, x, dx, theta_k, c.S, c.phi0, c.constants)

    dq_r, ddq_r, dk, yk2, s = at()
    Y = c.arm.regressor(q, dq, dq_r, ddq_r)
    plan = np.array([1e-6, 1e-3, 1e-9, 0.5])
    u = kernel.advance(
        Y, s, dk, yk2, theta_k.copy(), theta_d.copy(), mu.copy(), c.constants, plan, 1.0
    )[0]
    return {
        "read (mj_step1, mj_jacSite, x, dx)_s": per_call(arm.read),
        "law kernel (estimates, (12)-(13b), (14b))_s": per_call(at),
        "Pinocchio Y_d (3 regressor calls)_s": per_call(
            lambda: c.arm.regressor(q, dq, dq_r, ddq_r)
        ),
        "update and torque kernel_s": per_call(
            lambda: kernel.advance(
                Y, s, dk, yk2, theta_k.copy(), theta_d.copy(), mu.copy(), c.constants, plan, 1.0
            )
        ),
        "step (ctrl, timestep, mj_step2)_s": per_call(lambda: arm.step(u * 0, 1e-7, 0.0), 5000),
        "aba (Pinocchio)_s": per_call(lambda: c.arm.forward_dynamics(q, dq, u)),
    }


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
    rows, totals = [], {"mujoco_s": 0.0, "ideal_s": 0.0}
    tol = loop.Tolerance(s.law.rtol, s.law.atol)
    for i in chosen:
        start = time.perf_counter()
        _, done = loop.run_arm(i, mj_law, mj_plant.stepper(i), t_eval, mj_law.timing)
        mj_wall = time.perf_counter() - start
        start = time.perf_counter()
        _, nfev = loop.integrate_closed_loop(i, id_law, id_plant.dynamics(i), t_eval, tol)
        id_wall = time.perf_counter() - start
        raw = bare(mj_plant.stepper(i))["mj_step1+2_s"]
        totals["mujoco_s"] += mj_wall
        totals["ideal_s"] += id_wall
        rows.append({
            "robot": f"R{i + 1}",
            "mujoco": {"periods": done.steps, "wall_s": round(mj_wall, 2),
                       "us_per_period": round(mj_wall / done.steps * 1e6, 1),
                       "ratio_to_bare_mj_step": round(mj_wall / done.steps / raw, 1),
                       "shortest_period_s": done.smallest, "at_s": done.smallest_at,
                       "floored": done.floored},
            "ideal": {"rhs": nfev, "wall_s": round(id_wall, 2),
                      "us_per_rhs": round(id_wall / nfev * 1e6, 1)},
            "bare_mj_step1+2_us": round(raw * 1e6, 2),
        })  # fmt: skip
        print(json.dumps(rows[-1]), flush=True)
    parts = pieces(mj_law, mj_plant, chosen[0], 0.5 * t_eval[-1])
    print(json.dumps({
        "scenario": s.name, "duration_s": args.duration, "robots": len(rows),
        "totals_s": {k: round(v, 1) for k, v in totals.items()},
        "one_period_parts_us": {k.removesuffix("_s"): round(v * 1e6, 2) for k, v in parts.items()},
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
