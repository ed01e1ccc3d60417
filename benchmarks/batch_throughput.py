"""Many runs as one: runs per second and simulation-steps per second against batch size, beside
``mujoco.batch.Batch.step`` alone on the same model with the same threads (the physics' own limit
on this machine), as a ratio measured in the same run.

    python benchmarks/batch_throughput.py [--sizes 1,8,64,256] [--threads 1]

For each scenario and plant, one ``batch.run`` of R runs (seeds 0..R-1, the scenario's own
length cut to ``LENGTH``), then, on MuJoCo, ``Batch(model, R, threads).step`` for as many physics
steps as the runs took, with their last controls held. ``closed/bare`` is the closed loop's
simulation-steps per second over the bare batch's: what the law, network, recording and I/O cost
beside the physics they drive (1.0: nothing). Seeds 003 and 004 do not run as batches yet.
"""

import argparse
import time

from formation_mj import batch, runner, spec

# scenario -> simulated seconds per run (short: the table measures rates, not results)
LENGTH = {"circle-et-uniform": 4.0, "tvf-quadrifolium": 1.0, "observer-square-circle": 4.0}


def bare(s, runs: int, steps: int, threads: int) -> float:
    """Simulation-steps per second of Batch.step alone: ``steps`` steps of ``runs`` simulations of
    the scenario's plant, its robots at the runs' initial poses, their controls zero."""
    prepared = [runner.prepare(s, "mujoco", seed) for seed in range(runs)]
    laws, states, rngs = zip(*prepared, strict=True)
    plant = runner.build_plant([s] * runs, "mujoco", list(states), laws[0].command, list(rngs),
                               threads)  # fmt: skip
    b = getattr(plant, "inner", plant).batch
    per = max(1, steps // 50)
    start = time.perf_counter()
    for _ in range(steps // per):
        b.step(nstep=per)
    return runs * (steps // per) * per / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1,8,64,256")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    print("| scenario | plant | R | runs/s | sim-steps/s | Batch.step alone | closed/bare |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name, length in LENGTH.items():
        for plant in ("ideal", "mujoco"):
            for r in sizes:
                s = spec.load(name, ["robots.jitter=0.02"] if name.startswith("tvf") else [])
                start = time.perf_counter()
                results = batch.run([s] * r, plant, list(range(r)), length, threads=args.threads)
                wall = time.perf_counter() - start
                done = [x for x in results if not isinstance(x, Exception)]
                steps = sum(x.physics_steps for x in done)
                row = f"| {name} | {plant} | {r} | {len(done) / wall:.1f} | {steps / wall:.3g} |"
                if plant == "mujoco" and done:
                    raw = bare(s, r, done[0].physics_steps, args.threads)
                    row += f" {raw:.3g} | {steps / wall / raw:.2f} |"
                else:
                    row += " - | - |"
                print(row, flush=True)


if __name__ == "__main__":
    main()
