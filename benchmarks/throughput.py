"""Closed-loop throughput of every scenario, beside bare mj_step on the same model, with the loop's
own floor.

For each scenario and plant: the run's physics steps per wall second, and on MuJoCo bare
``mj_step`` on the same model right after it (``runner.run(baseline=True)``), their ratio, and the
shares of the loop's time (physics, observe + actuate, law, network, recording). The floor is the
same loop with the law replaced by a held zero command: what observing, actuating, recording and
stepping cost with no law at all, the best ratio this loop could reach with an instantaneous law.
Medians over repeats (the machine is shared and noisy: ratios are stable, absolutes drift).

    python benchmarks/throughput.py [SCENARIO ...] [--duration S] [--repeats R] [--out DIR]

Writes DIR/throughput.md and DIR/throughput.json (default DIR: reports/throughput).
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from formation_mj import spec, throughput
from formation_mj.evaluate import judge
from formation_mj.recording import Recording
from formation_mj.registry import PAPERS
from formation_mj.runner import BASELINE_STEPS, control_steps, run, sampled, setup

# Seed 004's continuous loop takes about a second per simulated 10 ms: a short window of it.
ARM_DURATION = 0.1


class HeldZero:
    """A law that commands zero every period and has no signals of its own (the loop still
    records the observation, the commands and the demand ratios): the loop's floor."""

    network = None

    def __init__(self, n: int) -> None:
        self.zero, self.constants = np.zeros((n, 2)), {}

    def step(self, t: float, obs) -> tuple[np.ndarray, dict]:
        return self.zero, {}


def floor_ratio(s: spec.ScenarioSpec, duration: float) -> float | None:
    """Physics steps per wall second of the sampled loop with a held zero command, over bare
    mj_step on the same model; None but for mobile robots in the sampled loop on MuJoCo (the
    zero command is a planar one)."""
    if PAPERS[s.law.kind].loop(s.law, "mujoco") is not None or s.law.team != "mobile":
        return None
    _, plant = setup(s, "mujoco", s.run.seed)
    steps = control_steps(s, "mujoco", duration)
    rec = Recording(t=np.arange(steps) * s.run.period("mujoco"))
    start = time.perf_counter()
    sampled(HeldZero(plant.n), plant, rec, None)
    loop = plant.physics_steps / (time.perf_counter() - start)
    return loop / plant.raw_rate(min(plant.physics_steps, BASELINE_STEPS))


def measure(name: str, duration: float, repeats: int) -> list[dict]:
    """Median throughput rows of one scenario, one per plant, with the floor on MuJoCo."""
    s = spec.load(name)
    length = ARM_DURATION if s.law.kind == "taskspace" else min(duration, s.run.duration)
    out = []
    for plant in s.plants:
        rows = [
            throughput.row(judge(run(s, plant, duration=length, baseline=True)))
            for _ in range(repeats)
        ]
        row = {
            k: statistics.median(r[k] for r in rows)
            if isinstance(rows[0][k], float)
            else rows[0][k]
            for k in rows[0]
        }
        row["duration_s"], row["repeats"] = length, repeats
        floors = [floor_ratio(s, length) for _ in range(repeats)] if plant == "mujoco" else []
        row["floor_ratio"] = statistics.median(floors) if floors and None not in floors else None
        out.append(row)
        print(json.dumps(row), flush=True)
    return out


# throughput.table's columns, with the run's length and the floor beside the ratio.
COLUMNS = (
    ("sim s", "duration_s", "g"),
    *throughput.COLUMNS[:4],
    ("floor", "floor_ratio", ".2f"),
    *throughput.COLUMNS[4:],
)


def main() -> None:
    """Measure every scenario named (default: all built-in ones) and write the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", help="default: every built-in scenario")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("reports/throughput"))
    args = ap.parse_args()
    rows = [r for n in args.scenarios or spec.builtin_names() for r in measure(n, args.duration,
            args.repeats)]  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "throughput.json").write_text(json.dumps(rows, indent=1) + "\n")
    table = "\n".join(throughput.table(rows, COLUMNS))
    (args.out / "throughput.md").write_text(
        "# Closed-loop throughput beside bare mj_step\n\n"
        f"Medians of {args.repeats} runs each; `floor`: the same loop with a held zero command "
        "(no law).\n\n" + table + "\n"
    )
    print(table)


if __name__ == "__main__":
    main()
