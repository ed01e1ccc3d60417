"""Where a closed loop's time goes: its physics steps per wall second beside bare ``mj_step`` on the
same model, and the shares of its phases (physics, plant I/O, law, network, recording).

Wall times, measured in one process on a shared machine: ratios are what to read, not absolutes.
"""

from formation_mj.recording import Outcome

# The loop's phases as the report shows them: (column, phase names summed into it).
SHARES = (
    ("physics", ("physics",)),
    ("observe + actuate", ("observe", "actuate")),
    ("law", ("law",)),
    ("network", ("network",)),
    ("recording", ("recording",)),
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
