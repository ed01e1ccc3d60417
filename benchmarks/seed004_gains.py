"""Seed 004 as a fixed-period digital controller: which adaptation gains every robot survives.

For each period and each (Gamma_k, Gamma_d) of a grid (every other gain the scenario's), every robot
is run on its own (``loop.run_arm``, the arms are independent given the estimates) until it
diverges or the run ends, so one robot's divergence does not hide another's. Prints a JSON line per
grid point (per robot: the last time its state was checked good [s], or the run's end) and, per
period, the largest pair (by Gamma_k Gamma_d, then Gamma_k) every robot survives.

    python benchmarks/seed004_gains.py [SCENARIO] [--plant mujoco] [--duration S]
        [--periods 0.001,0.01] [--gains 55,17,5.5,1.7,0.55,0.17,0.055 | --pairs GK:GD,...]
"""

import argparse
import json

import numpy as np

from formation_mj import spec
from formation_mj.errors import DivergenceError
from formation_mj.papers.taskspace import loop
from formation_mj.runner import setup


def survival(name: str, plant: str, period: float, gamma_k: float, gamma_d: float,
             duration: float) -> list[float]:  # fmt: skip
    """Per robot, how long it ran before diverging [s] (``duration`` when it did not)."""
    sets = ["law.controller=digital", f"law.period={period}", f"law.gamma_k={gamma_k}",
            f"law.gamma_d={gamma_d}"]  # fmt: skip
    s = spec.load(name, sets)
    law, team = setup(s, plant, s.run.seed)
    t_eval = np.arange(0.0, duration + 1e-9, s.run.control_period)
    law.estimate(t_eval[-1] + law.period)
    out = []
    for i in range(s.robots.n):
        arm = team.stepper(i)
        try:
            loop.run_arm(i, law, arm, t_eval, law.timing)
            out.append(float(t_eval[-1]))
        except DivergenceError:
            out.append(float(arm._checked_at))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default="taskspace-case-a")
    ap.add_argument("--plant", default="mujoco")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--periods", default="0.001,0.01")
    ap.add_argument("--gains", default="55,17,5.5,1.7,0.55,0.17,0.055")
    ap.add_argument("--pairs", default="", help="GK:GD,... in place of the grid of --gains")
    args = ap.parse_args()
    gains = [float(g) for g in args.gains.split(",")]
    pairs = [tuple(float(g) for g in p.split(":")) for p in args.pairs.split(",") if p] or [
        (gk, gd) for gk in gains for gd in gains
    ]
    for period in (float(p) for p in args.periods.split(",")):
        best = None
        for gk, gd in pairs:
            ran = survival(args.scenario, args.plant, period, gk, gd, args.duration)
            ends = min(ran) >= args.duration - 1e-9
            print(json.dumps({"period_s": period, "gamma_k": gk, "gamma_d": gd,
                              "every_robot_survives": ends,
                              "ran_s": [round(t, 3) for t in ran]}), flush=True)  # fmt: skip
            if ends and (best is None or (gk * gd, gk) > (best[0] * best[1], best[0])):
                best = (gk, gd)
        print(json.dumps({"period_s": period, "duration_s": args.duration,
                          "largest_pair_every_robot_survives": best}), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
