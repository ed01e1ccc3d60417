"""Seed 002's gain characterisation: its cost and its scaling, and the speed of one run.

The characterisation grid (every named topology x k_omega x k_zeta x mu x k1 x k2, each gain
log-spaced over at least a decade: 7 x 3 x 3 x 2 x 4 x 4 = 2016 runs of 60 s on the ideal plant)
runs three times, one after the other in this one process: on a pool of 1 worker, of 2 workers,
and as Ray tasks on a local instance of 2 CPUs. Reported: runs per second of each, the scaling
ratios, whether the three gave the same rows bit for bit, and the machine's own scaling for two
processes (the same NumPy workload alone and two at once), the ceiling the ratios are read
against. Then a 60-s run of observer-square-circle on each plant, one by one through
``runner.run`` (median of 3).

    python benchmarks/observer_characterisation.py [--out DIR] [--no-ray] [--seeds N]

Writes DIR/observer-characterisation.md (the timings, then the characterisation section that
``formation-mj sweep`` writes, with its maps) and .json (default DIR: reports/observer).
"""

import argparse
import json
import multiprocessing
import statistics
import time
from pathlib import Path

import numpy as np

from formation_mj import runner, spec, sweep
from formation_mj.evaluate import json_safe
from formation_mj.papers.observer.characterisation import report

SCENARIO = "observer-square-circle"
GRID = [
    "law.topology=chain,cycle,ring,star,complete,ring-2pin,cycle-allpin",
    "law.k_omega=0.3,1.0,3.0",
    "law.k_zeta=0.5,2.0,8.0",
    "law.mu=0.3,3.0",
    "law.k1=0.1,0.3,1.0,3.0",
    "law.k2=0.1,0.3,1.0,3.0",
]


def _spin(_: int) -> float:
    """A fixed NumPy workload of about 3 s on 4-robot-sized arrays; its own wall seconds."""
    a = np.zeros((64, 5, 4, 4))
    start = time.perf_counter()
    for _ in range(300_000):
        a = a * 1.0000001 + 0.1
    return time.perf_counter() - start


def machine_ceiling() -> float:
    """The scaling this machine gives two independent processes: 2 t_1 / max(t_2) for the same
    fixed workload run alone (t_1) and on two processes at once (t_2, each timed inside)."""
    alone = _spin(0)
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        together = pool.map(_spin, [0, 1])
    return 2 * alone / max(together)


def timed_sweep(jobs, workers: int, ray: bool) -> tuple[list[dict], float]:
    """Rows of the jobs and the wall seconds they took (Ray's start and stop not counted)."""
    if ray:
        with sweep.RayRunner(workers) as backend:
            start = time.perf_counter()
            rows = sweep.execute(jobs, workers, backend=backend)
            return rows, time.perf_counter() - start
    start = time.perf_counter()
    rows = sweep.execute(jobs, workers)
    return rows, time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="reports/observer")
    p.add_argument("--no-ray", action="store_true", help="skip the Ray run")
    p.add_argument("--seeds", type=int, default=1, help="seeds per grid point")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs, record = sweep.plan(SCENARIO, "ideal", list(range(args.seeds)), (), GRID, None)
    results = {}
    reference = None
    for label, workers, ray in (("pool, 1 worker", 1, False), ("pool, 2 workers", 2, False),
                                ("Ray, 2 workers", 2, True)):  # fmt: skip
        if ray and args.no_ray:
            continue
        rows, wall = timed_sweep(jobs, workers, ray)
        text = json.dumps([{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows])
        reference = reference or text
        results[label] = {"runs": len(rows), "wall_s": wall, "runs_per_s": len(rows) / wall,
                          "identical_to_first": text == reference}  # fmt: skip
        print(f"{label}: {len(rows)} runs in {wall:.1f} s, {len(rows) / wall:.1f} runs/s, "
              f"identical rows: {text == reference}", flush=True)  # fmt: skip
    one = results["pool, 1 worker"]["runs_per_s"]
    for r in results.values():
        r["scaling_vs_1_worker"] = r["runs_per_s"] / one
    ceiling = machine_ceiling()
    print(f"this machine's own 2-process scaling: {ceiling:.2f}", flush=True)
    s = spec.load(SCENARIO)
    single = {}
    for plant in ("ideal", "mujoco"):
        walls = []
        for _ in range(3):
            start = time.perf_counter()
            runner.run(s, plant)
            walls.append(time.perf_counter() - start)
        single[plant] = statistics.median(walls)
        print(f"one 60-s run on {plant}: {single[plant]:.3f} s wall (median of 3)", flush=True)
    table = [
        f"| {k} | {r['wall_s']:.1f} | {r['runs_per_s']:.1f} | {r['scaling_vs_1_worker']:.2f} "
        f"| {r['identical_to_first']} |"
        for k, r in results.items()
    ]
    lines = [
        "# Seed 002: the gain characterisation's cost",
        "",
        f"{len(jobs)} runs of {s.run.duration:g} s (grid: {' '.join(GRID)}), ideal plant.",
        "",
        "| how | wall [s] | runs/s | scaling vs 1 worker | rows identical |",
        "|---|---|---|---|---|",
        *table,
        "",
        f"This machine's own scaling for two processes (a fixed NumPy workload alone, then on "
        f"two processes at once, in this run): {ceiling:.2f}.",
        "",
        f"One 60-s run of {SCENARIO} through runner.run: ideal {single['ideal']:.3f} s, "
        f"MuJoCo {single['mujoco']:.3f} s (median of 3).",
        "",
        *report(rows, record, out),
    ]
    (out / "observer-characterisation.md").write_text("\n".join(lines) + "\n")
    (out / "observer-characterisation.json").write_text(
        json.dumps(
            json_safe({"sweeps": results, "machine_ceiling": ceiling, "single_run_s": single}),
            indent=1,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
