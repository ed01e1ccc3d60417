"""What a falsifier's generation costs beside a sweep batch of the same runs, and a whole search.

    python benchmarks/falsify_speed.py [SCENARIO] [--claim ID] [--plant P] [--population N]
                                       [--budget B] [--workers W]

1. One generation: N points drawn from the domain; the same N runs as a sweep's jobs
   (``sweep.execute`` on a warm pool), then as a CMA-ES generation of ``falsify`` (ask, redraws
   into the hypotheses, overrides, the runs, tell) on the same pool. The ratio is what the search
   adds to the runs. Measured twice in alternation; the medians are printed.
2. A whole search: ``falsify`` of the claim at the budget, the wall time and the runs used.
"""

import argparse
import statistics
import time

import numpy as np

from formation_mj import domain, falsify, spec, sweep


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default="circle-et-uniform")
    p.add_argument("--claim", default="no-collision")
    p.add_argument("--plant", default="ideal")
    p.add_argument("--population", type=int, default=64)
    p.add_argument("--budget", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args()
    s = spec.load(args.scenario)
    space = domain.Space(s)
    points = space.sample(np.random.default_rng(0), args.population)
    jobs = [sweep.Job(k, s.source, space.overrides(x), args.plant, space.seed, None)
            for k, x in enumerate(points)]  # fmt: skip
    with sweep.Pool(sweep._chunk, args.workers) as pool:
        sweep.execute(jobs[: 2 * args.workers], args.workers, backend=pool)  # workers warm
        plain, searched = [], []
        for _ in range(2):
            t = time.perf_counter()
            sweep.execute(jobs, args.workers, backend=pool)
            plain.append(time.perf_counter() - t)
            finder = falsify.Falsifier(space, args.plant, None, args.workers, pool,
                                       args.population)  # fmt: skip
            t = time.perf_counter()
            finder.search(args.claim, "cma", args.population, 0)
            searched.append(time.perf_counter() - t)
        a, b = statistics.median(plain), statistics.median(searched)
        print(f"{args.scenario} on {args.plant}, {args.population} runs, {args.workers} workers:")
        print(f"  a sweep batch of them     {a:7.2f} s")
        print(f"  a falsify generation      {b:7.2f} s   ({b / a:.2f} x the sweep batch)")
        finder = falsify.Falsifier(space, args.plant, None, args.workers, pool, args.population)
        t = time.perf_counter()
        found = finder.search(args.claim, "cma", args.budget, 0)
        wall = time.perf_counter() - t
    what = (f"falsified in {found.found + 1} runs" if found.found is not None
            else f"not falsified (smallest margin {found.best['margin']:+.4g})")  # fmt: skip
    print(f"  falsify {args.claim} --budget {args.budget}: {found.runs} runs in {wall:.1f} s "
          f"({found.runs / wall:.1f} runs/s), {what}")  # fmt: skip


if __name__ == "__main__":
    main()
