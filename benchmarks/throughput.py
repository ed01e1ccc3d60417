"""Closed-loop throughput of a scenario on the MuJoCo plant, as a ratio to raw mj_step.

Both are measured in this process on the same compiled model, interleaved, and the medians compared
(the machine is shared and noisy: ratios are stable, absolute numbers drift). The raw baseline steps
the same scene with the wheels held at a steady cruise command, so it pays for the same contacts.

    python benchmarks/throughput.py [SCENARIO] [--duration S] [--repeats R] [--set KEY=VALUE ...]
"""

import argparse
import json
import statistics
import time

import mujoco
import numpy as np

from formation_mj import spec
from formation_mj.runner import run, setup


def raw_steps_per_s(model: mujoco.MjModel, poses_plant, steps: int) -> float:
    """Physics steps per wall second of bare ``mj_step`` on ``model``, robots driving."""
    data = mujoco.MjData(model)
    wheels, _ = poses_plant.wheel_speeds(np.tile([0.5, 0.3], (poses_plant.n, 1)))
    data.ctrl[poses_plant._ctrl] = wheels
    start = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    return steps / (time.perf_counter() - start)


def main() -> None:
    """Measure and print a JSON line and a short table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="tvf-quadrifolium")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    s = spec.load(args.scenario, args.set)
    _, plant = setup(s, "mujoco", s.run.seed)
    steps = round(args.duration / plant.model.opt.timestep)
    raw, loop, rtf = [], [], []
    for _ in range(args.repeats):
        raw.append(raw_steps_per_s(plant.model, plant, steps))
        r = run(s, "mujoco", duration=args.duration)
        loop.append(r.physics_steps / r.wall_time_s)
        rtf.append(r.sim_time_s / r.wall_time_s)
    out = {
        "scenario": s.name,
        "robots": s.robots.n,
        "timestep_s": plant.model.opt.timestep,
        "control_period_s": s.run.period("mujoco"),
        "raw_steps_per_s": statistics.median(raw),
        "closed_loop_steps_per_s": statistics.median(loop),
        "closed_loop_sim_s_per_wall_s": statistics.median(rtf),
        "ratio": statistics.median(loop) / statistics.median(raw),
        "repeats": args.repeats,
    }
    print(json.dumps(out))
    print(
        f"raw mj_step {out['raw_steps_per_s']:.0f} steps/s, closed loop "
        f"{out['closed_loop_steps_per_s']:.0f} steps/s "
        f"({out['closed_loop_sim_s_per_wall_s']:.1f} sim s per wall s): ratio {out['ratio']:.2f}"
    )


if __name__ == "__main__":
    main()
