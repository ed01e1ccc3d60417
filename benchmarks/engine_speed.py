"""The one engine's speed targets, measured in one process, one after another (ratios are what
to read: the machine is shared).

- an 80-s ``tvf-quadrifolium`` run on the ideal plant, through the compiled periods and through
  the sampled loop calling the same kernels (the ratio is what compiling the loop gave);
- the same for 200 s of ``circle-et-uniform-zeno`` and 60 s of ``observer-square-circle``;
- ``taskspace-case-a`` for 30 s on each plant (command time: its loops, estimators included);
- a 1000-run ``sweep circle-et-uniform --plant ideal --workers 2`` (its command time).

Each run is timed from the call to its result (compilation excluded: one short warm-up first).

    python benchmarks/engine_speed.py [--no-sweep]
"""

import argparse
import subprocess
import sys
import tempfile
import time

from formation_mj import runner, spec

RUNS = (("tvf-quadrifolium", "ideal", 80.0), ("circle-et-uniform-zeno", "ideal", 200.0),
        ("observer-square-circle", "ideal", 60.0))  # fmt: skip
ARMS = ("taskspace-case-a", 30.0)


def timed(s, plant: str, duration: float) -> float:
    start = time.perf_counter()
    runner.run(s, plant, duration=duration)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-sweep", action="store_true", help="leave out the 1000-run sweep")
    args = ap.parse_args()
    rows = []
    for name, plant, length in RUNS:
        s = spec.load(name)
        law = type(runner.prepare(s, plant, 0)[0])
        timed(s, plant, 10 * s.run.period(plant))  # warm-up: kernels loaded or compiled
        fast = timed(s, plant, length)
        motion, law.motion = law.motion, None  # the sampled loop, calling the same kernels
        try:
            slow = timed(s, plant, length)
        finally:
            law.motion = motion
        rows.append(
            f"| {name} | {plant} | {length:g} | {fast:.2f} | {slow:.2f} | {slow / fast:.1f} |"
        )
    name, length = ARMS
    s = spec.load(name)
    arms = []
    for plant in s.plants:
        timed(s, plant, 0.05)
        arms.append(f"| {name} | {plant} | {length:g} | {timed(s, plant, length):.2f} |")
    print(
        "| scenario | plant | sim s | compiled periods [s] | sampled loop, same kernels [s] | ratio |"
    )
    print("|---|---|---:|---:|---:|---:|")
    print("\n".join(rows))
    print("\n| scenario | plant | sim s | run [s] |\n|---|---|---:|---:|")
    print("\n".join(arms))
    if not args.no_sweep:
        with tempfile.TemporaryDirectory() as out:
            argv = [sys.executable, "-m", "formation_mj.cli", "sweep", "circle-et-uniform",
                    "--plant", "ideal", "--seeds", "1000", "--workers", "2", "--out", out]  # fmt: skip
            start = time.perf_counter()
            subprocess.run(argv, capture_output=True, check=False)
            print(f"\n1000-run sweep circle-et-uniform --plant ideal --workers 2: "
                  f"{time.perf_counter() - start:.1f} s of command time")  # fmt: skip


if __name__ == "__main__":
    main()
