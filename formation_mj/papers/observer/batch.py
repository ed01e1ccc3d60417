"""Many runs of seed 002 on the ideal plant as one vectorised integration (the sweeps' path).

The runs are independent: R teams of N unicycles are one ``IdealUnicycle`` of R N robots, and the
law is one ``ObserverLaw`` over R runs. Each step is the generic sampled loop's (observe, law,
actuate, record, advance) with every array one axis longer, and every operation elementwise or a
sum within one run, so each run's bits are those of its own ``runner.run`` (tested).
"""

import time

import numpy as np

from formation_mj import runner
from formation_mj.observations import columns
from formation_mj.papers.observer.law import Gains, ObserverLaw
from formation_mj.plants.mobile import IdealUnicycle
from formation_mj.recording import Recording, RunResult
from formation_mj.schema import ScenarioSpec


def batch(specs: list[ScenarioSpec], seeds: list[int], duration: float | None) -> list[RunResult]:
    """Run ``specs[r]`` with ``seeds[r]`` on the ideal plant, all at once.

    Raises:
        ValueError: the runs differ in control period, length or team size (a sweep over one of
            those): the sweep then runs the chunk job by job.
        ScenarioError, DivergenceError: as ``runner.run`` (then run them one by one to tell
            which run failed).
    """
    first = specs[0]
    period = first.run.period("ideal")
    steps = runner.control_steps(first, "ideal", duration)
    for s in specs:
        if (s.run.period("ideal"), runner.control_steps(s, "ideal", duration), s.robots.n) != (
            period, steps, first.robots.n
        ):  # fmt: skip
            raise ValueError(f"{s.name}: a batch needs one period, length and team size")
    laws, plants = zip(
        *(runner.setup(s, "ideal", seed) for s, seed in zip(specs, seeds, strict=True)), strict=True
    )
    r, n = len(specs), first.robots.n
    law = ObserverLaw(Gains.stack([lw.g for lw in laws]), period, batched=True)
    plant = IdealUnicycle(np.concatenate([p.state for p in plants]), period)
    per_robot = {*columns(plant.observe()), "commands", "demand_ratio"}  # (R N, ...) columns
    rec = Recording(t=np.arange(steps) * period, budget=runner.memory_budget())
    start = time.perf_counter()
    with np.errstate(all="ignore"):  # non-finite states are caught by the plant's check
        runner.sampled(law, plant, rec, None)  # the generic loop, every array one axis longer
    wall = (time.perf_counter() - start) / r
    results = []
    for i, (s, seed, lw) in enumerate(zip(specs, seeds, laws, strict=True)):
        own = {}
        for name, c in rec.columns.items():  # a run's robots, or its row of the law's signals
            if name in per_robot:
                c = c.reshape(steps, r, n, *c.shape[2:])
            own[name] = np.ascontiguousarray(c[:, i if c.shape[1] == r else 0])
        phases = {k: v / r for k, v in rec.phases.items()}
        own_rec = Recording(t=rec.t.copy(), columns=own, phases=phases)
        # the shared plant stands for each run's: the same period, steps and (no) limits
        results.append(runner.result(s, "ideal", seed, own_rec, wall, lw, plant))
    return results
