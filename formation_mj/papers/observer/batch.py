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
    t = np.arange(steps) * period
    times = t.tolist()
    cols: dict[str, np.ndarray] = {}
    start = time.perf_counter()
    with np.errstate(all="ignore"):  # non-finite states are caught by the plant's check
        for k in range(steps):
            obs = plant.observe()
            command, signals = law.step(times[k], obs)
            ratio = plant.actuate(command)
            row = {
                **{name: v.reshape(r, n, -1) for name, v in columns(obs).items()},
                "demand_ratio": ratio.reshape(r, n),
                "commands": command.reshape(r, n, 2),
                **signals,
            }
            if not cols:
                cols = {name: np.zeros((steps, *v.shape), v.dtype) for name, v in row.items()}
            for name, v in row.items():
                cols[name][k] = v
            plant.advance()
    wall = (time.perf_counter() - start) / r
    results = []
    for i, (s, seed, lw) in enumerate(zip(specs, seeds, laws, strict=True)):
        own = {
            name: np.ascontiguousarray(c[:, i if c.shape[1] == r else 0])
            for name, c in cols.items()
        }
        results.append(
            RunResult(
                spec=s,
                plant="ideal",
                seed=seed,
                period=period,
                recording=Recording(t=t.copy(), columns=own),
                wall_time_s=wall,
                physics_steps=steps,
                sim_time_s=steps * period,
                timestep=period,
                constants=dict(lw.constants),
                counts=lw.summary(),
                seed_draws=runner.seed_draws(s),
            )
        )
    return results
