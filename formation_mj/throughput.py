"""Where a closed loop's time goes: its physics steps per wall second beside bare ``mj_step`` on the
same model, and the shares of its phases (physics, plant I/O, law, network, recording).

Wall times, measured in one process on a shared machine: ratios are what to read, not absolutes.
"""

import time

from formation_mj.recording import Outcome

# The loop's phases as the report shows them: (column, phase names summed into it).
SHARES = (
    ("physics", ("physics",)),
    ("observe + actuate", ("observe", "actuate")),
    ("law", ("law",)),
    ("network", ("network",)),
    ("recording", ("recording",)),
    ("compiled period", ("compiled",)),  # law, network, plant and recording in one kernel
)


def row(outcome: Outcome) -> dict[str, float | str | None]:
    """One run's throughput: steps per wall second, closed loop and raw, their ratio, and the
    share of the loop's time in each of SHARES (None where the loop does not time its phases)."""
    r = outcome.result
    loop = r.physics_steps / r.wall_time_s if r.wall_time_s > 0 else float("nan")
    raw = r.raw_steps_per_s
    timed = sum(r.phase_s.values())
    shares = {
        name: sum(r.phase_s[p] for p in parts if p in r.phase_s) / timed
        if timed > 0 and any(p in r.phase_s for p in parts)
        else None
        for name, parts in SHARES
    }
    physics = r.phase_s.get("physics", 0.0)
    in_loop = r.physics_steps / physics if physics > 0 else None
    return {
        "scenario": r.spec.name,
        "plant": r.plant,
        "seed": r.seed,
        "periods_per_s": r.sim_time_s / r.period / r.wall_time_s if r.wall_time_s > 0 else None,
        "closed_loop_steps_per_s": loop,
        "raw_steps_per_s": raw,
        "ratio": loop / raw if raw else None,
        # mj_step inside the loop, between Python calls, against bare: the caches' share of the gap
        "physics_in_loop_ratio": in_loop / raw if raw and in_loop else None,
        **shares,
    }


# The table's number columns: (header, key of a row, format).
COLUMNS = (
    ("control periods / s", "periods_per_s", ".0f"),
    ("steps / s", "closed_loop_steps_per_s", ".0f"),
    ("raw mj_step / s", "raw_steps_per_s", ".0f"),
    ("ratio", "ratio", ".2f"),
    ("mj_step in loop / raw", "physics_in_loop_ratio", ".2f"),
)


def table(rows: list[dict], columns: tuple[tuple[str, str, str], ...] = COLUMNS) -> list[str]:
    """Markdown: one line per row (``row``'s dicts), the number columns, then the shares."""
    head = ["scenario", "plant", "seed", *(h for h, _, _ in columns)]
    head += [f"{n} share" for n, _ in SHARES]
    lines = ["| " + " | ".join(head) + " |", "|---|---|---:|" + "---:|" * (len(head) - 3)]
    for r in rows:
        cells = [r["scenario"], r["plant"], str(r["seed"])]
        cells += ["n/a" if r[k] is None else format(r[k], f) for _, k, f in columns]
        cells += ["n/a" if r[name] is None else f"{100 * r[name]:.0f} %" for name, _ in SHARES]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


# The batch benchmark: the built-in scenarios tagged TAG, each run SECONDS long (or one control
# period where that is longer: seed 003's 55-s iteration), in batches of BATCH_SIZES while a batch
# is at most PHYSICS_STEPS physics steps (seed 003's iteration is 27 500 steps of three robots: 64
# of them take about half a minute). The table measures rates, not results.
TAG = "batch-benchmark"
SECONDS = 1.0
BATCH_SIZES = (1, 8, 64, 256)
PHYSICS_STEPS = 2**21
JITTER = "robots.jitter=0.02"  # runs whose seed draws nothing would be copies: their starts moved


def batch_rows(
    sizes=BATCH_SIZES,
    threads: int = 1,
    names=None,
    seconds: float = SECONDS,
    cap: int = PHYSICS_STEPS,
) -> list[dict]:
    """Runs per second and simulation-steps per second of ``runner.runs`` against batch size R,
    for each scenario on both plants, beside ``mujoco.batch.Batch.step`` alone on the same batch
    (model, R, threads) from the runs' last states with their last commands held
    (``baseline=True``): the physics' own limit on this machine. ``runs_per_s`` and
    ``steps_per_s`` count the whole call; ``closed_over_bare`` is the closed loop's rate (its
    loop alone) over the bare one: 1 when the law, network, recording and I/O cost nothing. One
    warm-up run of one period first (imports, the scene compiled once), which also gives the
    physics steps a period takes. ``names``: the scenarios (default: those tagged TAG); ``cap``: the
    most physics steps of a batch."""
    from formation_mj import catalog, runner, spec

    if names is None:
        names = [e.name for e in catalog.entries() if TAG in e.tags]
    out = []
    for name in names:
        s = spec.load(name)
        if not runner.seed_draws(s) and s.robots.track is None:
            s = spec.load(name, [JITTER])
        for plant in ("ideal", "mujoco"):
            period = s.run.period(plant)
            length = min(s.run.duration, max(period, seconds))
            (warm,) = runner.runs([s], plant, [0], period)
            steps_per_run = warm.physics_steps * round(length / period)
            for r in (r for r in sizes if r == 1 or r * steps_per_run <= cap):
                start = time.perf_counter()
                results = runner.runs(
                    [s] * r, plant, list(range(r)), length, threads=threads, baseline=True
                )
                wall = time.perf_counter() - start
                done = [x for x in results if not isinstance(x, Exception)]
                steps = sum(x.physics_steps for x in done)
                loop = sum(x.wall_time_s for x in done)  # each run's share of the loop
                bare = done[0].raw_steps_per_s if done else None
                out.append(
                    {
                        "scenario": name,
                        "plant": plant,
                        "runs": r,
                        "threads": threads,
                        "runs_per_s": len(done) / wall,
                        "steps_per_s": steps / wall,
                        "bare_steps_per_s": bare,
                        "closed_over_bare": steps / loop / bare if bare else None,
                    }
                )
    return out


def batch_table(rows: list[dict]) -> list[str]:
    """The batch benchmark's markdown table."""
    lines = [
        "| scenario | plant | R | runs/s | sim-steps/s | Batch.step alone | closed/bare |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        bare = "-" if r["bare_steps_per_s"] is None else f"{r['bare_steps_per_s']:.3g}"
        ratio = "-" if r["closed_over_bare"] is None else f"{r['closed_over_bare']:.2f}"
        lines.append(
            f"| {r['scenario']} | {r['plant']} | {r['runs']} | {r['runs_per_s']:.1f} | "
            f"{r['steps_per_s']:.3g} | {bare} | {ratio} |"
        )
    return lines
