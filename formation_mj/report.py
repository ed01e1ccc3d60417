"""The bench report: every scenario of a suite on each of its plants, side by side (md + json + png)."""

import json
import math
import time
from collections import Counter
from pathlib import Path

from formation_mj import __version__, page, tasks, throughput
from formation_mj.degradation import Study
from formation_mj.evaluate import summary
from formation_mj.formatting import cell, fmt
from formation_mj.fragility import label
from formation_mj.outputs import write_figures
from formation_mj.recording import Outcome
from formation_mj.registry import PAPERS

# Costs every run has, shown first in each scenario's cost table: (label, value of an outcome).
COSTS = [
    ("control period [s]", lambda o: o.result.period),
    ("physics steps (continuous laws: right-hand sides)", lambda o: o.result.physics_steps),
    ("wall time [s]", lambda o: o.result.wall_time_s),
    ("simulated s per wall s", lambda o: o.result.sim_time_s / o.result.wall_time_s),
    ("physics steps per wall s", lambda o: o.result.physics_steps / o.result.wall_time_s),
    ("time with an actuator saturated [s]", lambda o: o.metrics["saturation_time_s"]),
    ("largest actuator demand / limit", lambda o: _limited(o, o.metrics["max_demand_ratio"])),
]
# Rows every run may have, shown where some plant has a finite value (label, metric names).
LIMITS = (
    ("plant acceleration limit [m/s^2] (wheeled robots)", ("max_acceleration_m_s2",)),
    ("plant speed limit [m/s] (wheeled robots)", ("max_speed_limit_m_s",)),
)


def _limited(o: Outcome, value: float) -> float | str:
    """A value only meaningful on a plant with actuator limits."""
    return value if o.result.limited else "no limits"


def scenario_section(
    outcomes: list[Outcome], figures: list[Path], root: Path, trials: list[str] = ()
) -> list[str]:
    """Markdown of one scenario: claims with margins per plant (and ``trials``, the line on its
    other trials), published vs measured, costs."""
    spec = outcomes[0].result.spec
    lines = [
        f"## {spec.name}: {spec.title}",
        "",
        f"*{spec.paper.citation}*, {spec.paper.section}.",
        "",
    ]
    lines += [
        "| claim | source | "
        + " | ".join(f"{o.result.plant}: measured / bound (margin)" for o in outcomes)
        + " |"
    ]
    lines += ["|---|---|" + "---|" * len(outcomes)]
    for k, claim in enumerate(outcomes[0].claims):
        cells = []
        for o in outcomes:
            c = o.claims[k]
            if c.passed is None:
                cells.append(f"n/a: the run ends before t = {c.after:g} s")
                continue
            mark = "PASS" if c.passed else "**FAIL**"
            robust = f", {label(c)}" if c.robustness is not None else ""
            cells.append(f"{mark} {fmt(c.measured)} / {fmt(c.bound)} ({fmt(c.margin)}){robust}")
        when = (
            f" (t >= {claim.after:g} s)"
            if claim.check in ("below_after", "above_after")
            else " (whole run)"
        )
        lines.append(f"| `{claim.id}`{when} | {cell(claim.source)} | " + " | ".join(cells) + " |")
    lines += ["", *trials] if trials else []
    lines += [""] + [f"- `{c.id}` bound: {cell(c.why)}" for c in spec.claims if c.why]
    lines += [
        "",
        "| published quantity | paper | " + " | ".join(o.result.plant for o in outcomes) + " |",
        "|---|---|" + "---|" * len(outcomes),
    ]
    for pub in spec.published:
        lines.append(
            f"| {pub.quantity} | {pub.paper} | "
            + " | ".join(fmt(o.metrics[pub.metric]) for o in outcomes)
            + " |"
        )
    lines += [
        "",
        "| cost | " + " | ".join(o.result.plant for o in outcomes) + " |",
        "|---|" + "---|" * len(outcomes),
    ]
    for name, get in COSTS:
        lines.append(f"| {name} | " + " | ".join(fmt(get(o)) for o in outcomes) + " |")
    for name, keys in (*LIMITS, *PAPERS[spec.law.kind].report_rows):
        if any(math.isfinite(o.metrics[k]) for o in outcomes for k in keys):
            values = [", ".join(fmt(o.metrics[k]) for k in keys) for o in outcomes]
            lines.append(f"| {cell(name)} | " + " | ".join(values) + " |")
    lines += [""]
    lines += [f"![{p.stem}]({p.relative_to(root).as_posix()})" for p in figures]
    if spec.notes:
        lines += [
            "",
            "Choices made where the paper is silent:",
            "",
            "```",
            spec.notes.strip(),
            "```",
        ]
    return [*lines, ""]


def promises(groups: list[list[Outcome]]) -> tuple[list[str], list[page.Promise]]:
    """Every paper's promises by plant: each scenario's headline claims (its domain's, else all),
    with the verdict, the margin and the robustness mark of the file's seed's run; and the
    plants, in suite order."""
    plants = list(dict.fromkeys(o.result.plant for g in groups for o in g))
    rows = []
    ordered = sorted(groups, key=lambda g: g[0].result.spec.paper.seed)  # stable: suite order
    for g in ordered:
        spec = g[0].result.spec
        by_plant = {o.result.plant: o for o in first_trials(g)}
        ids = [c.id for c in spec.claims]
        ids = spec.domain.headline(ids) if spec.domain is not None else ids
        for claim in ids:
            cells = {}
            for plant in plants:
                o = by_plant.get(plant)
                c = None if o is None else next(c for c in o.claims if c.id == claim)
                if c is None:
                    continue
                if c.passed is None:
                    cells[plant] = page.Verdict("na")
                else:
                    mark = label(c) if c.robustness is not None else ""
                    cells[plant] = page.Verdict("pass" if c.passed else "fail", fmt(c.margin), mark)
            rows.append(page.Promise(spec.paper.seed, spec.name, _anchor(spec), claim, cells))
    return plants, rows


def verdicts_section(groups: list[list[Outcome]]) -> list[str]:
    """The markdown of :func:`promises`: a row per promise, a column per plant."""
    plants, rows = promises(groups)
    if not rows:
        return []
    lines = []
    for p in rows:
        cells = []
        for plant in plants:
            v = p.cells.get(plant)
            if v is None:
                cells.append("")
            elif v.state == "na":
                cells.append("n/a")
            else:
                verdict = "PASS" if v.state == "pass" else "**FAIL**"
                cells.append(f"{verdict} {v.margin}" + f", {v.mark}" * bool(v.mark))
        lines.append(f"| {p.seed} | [{p.scenario}](#{p.anchor}) | `{p.claim}` | "
                     + " | ".join(cells) + " |")  # fmt: skip
    return [
        "## Promises by plant",
        "",
        "Each scenario's headline promises (its `[domain]`'s claims) on each plant: the verdict "
        "of the file's seed's run, its margin (positive holds), and its robustness: `robust (K)` "
        "where all K runs of its fragility ensemble (each start and gain of the domain moved by "
        "a relative 1e-9) agree with it, `fragile k/K [lowest, highest margin]` where k of them "
        "reverse it. A fragile verdict says more of rounding than of the law.",
        "",
        "| paper | scenario | promise | " + " | ".join(plants) + " |",
        "|---|---|---|" + "---|" * len(plants),
        *lines,
        "",
    ]


def _anchor(spec) -> str:
    """The markdown anchor of a scenario's section heading."""
    return page.slug(f"{spec.name}: {spec.title}")


def timing(
    outcomes: list[Outcome], wall_s: float, workers: int, figures: bool, studies: list[Study] = ()
) -> list[str]:
    """The suite's wall time, and its runs' wall times summed per paper (a study's, its own)."""
    per_paper: dict[str, float] = {}
    for o in outcomes:
        seed = o.result.spec.paper.seed
        per_paper[seed] = per_paper.get(seed, 0.0) + o.result.wall_time_s
    papers = ", ".join(f"seed {k} {v:.0f} s" for k, v in sorted(per_paper.items()))
    swept = sum(len(s.jobs) for s in studies)
    return [
        f"Wall time: {wall_s:.0f} s for {len(outcomes)} runs"
        f"{f' and {swept} runs of {len(studies)} degradation studies' * bool(studies)}"
        f"{' and their figures' * figures} on {workers} worker{'s' * (workers > 1)}"
        + (f"; the runs' own wall times summed per paper: {papers}." if papers else "."),
        "",
    ]


def stopped_section(stopped: list[dict]) -> list[str]:
    """The runs that diverged: each broke its scenario's promises, and the suite fails."""
    if not stopped:
        return []
    rows = [
        f"| {r['scenario']} | {r['plant']} | {r['seed']} | {cell(r['error'])} |"
        for r in sorted(stopped, key=lambda r: (r["scenario"], r["plant"], r["seed"]))
    ]
    return [
        "## Runs that stopped",
        "",
        "These runs diverged (a MuJoCo warning, a non-finite state, a stalled oracle): they have "
        "no claims to judge, broke their scenario's promises, and fail the suite.",
        "",
        "| scenario | plant | seed | where and why |",
        "|---|---|---|---|",
        *rows,
        "",
    ]


def throughput_section(outcomes: list[Outcome]) -> list[str]:
    """Every run's throughput, MuJoCo runs beside bare mj_step on their own model."""
    if not outcomes:  # a suite of studies alone
        return []
    return [
        "## Throughput",
        "",
        "Physics steps per wall second of each closed loop, and of bare `mj_step` on the same "
        "model from the run's last state with its last commands held (measured right after the run, "
        "in the same process); the shares are of the sampled loop's own time (seed 004's "
        "continuous loop does not time its phases). `mj_step in loop / raw` is the physics phase's "
        "own rate against bare `mj_step`: what the Python between the steps costs the physics "
        "itself, through the caches. One run on a shared machine: read the ratios, not the "
        "absolutes.",
        "",
        *throughput.table([throughput.row(o) for o in outcomes]),
        "",
    ]


def batch_section(rows: list[dict]) -> list[str]:
    """The batch benchmark: many runs as one against batch size, beside the physics alone."""
    if not rows:
        return []
    threads = rows[0]["threads"]
    return [
        "## Many runs as one",
        "",
        "Runs per second and simulation-steps per second of R runs stepped as one batch "
        "(`formation_mj/runner.py`: one law call per control period for all R, the MuJoCo plant "
        f"a `mujoco.batch.Batch` on {threads} thread(s)), beside `Batch.step` alone on the same "
        "batch (model, R, threads) from the runs' last states with their last commands held (the "
        "physics' own limit on this machine). `closed/bare` is the closed loop's rate over it: "
        "what the law, network, recording and I/O cost beside the physics they drive (1.0: "
        "nothing; seed 003's runs end in a pause, whose resting robots step cheaper than its "
        "goes). `runs/s` and `sim-steps/s` count the whole call, set-up included. Measured in this "
        "process after the suite, one run each on a shared machine: read the ratios. The "
        "scenarios are those tagged `batch-benchmark`, each run one second or one control period "
        "where that is longer; a batch stops growing at 2^21 physics steps. The same table: "
        "`python benchmarks/batch_throughput.py`.",
        "",
        *throughput.batch_table(rows),
        "",
    ]


def first_trials(outcomes: list[Outcome]) -> list[Outcome]:
    """A scenario's first trial on each plant (its file's seed, or the next one where that run
    stopped), from outcomes in plant-then-seed order: what its section details."""
    firsts: dict[str, Outcome] = {}
    for o in outcomes:
        firsts.setdefault(o.result.plant, o)
    return list(firsts.values())


def trials_line(outcomes: list[Outcome]) -> list[str]:
    """Where a scenario has several trials: on each plant, how many passed every claim, and the
    claims that failed in how many."""
    spec = outcomes[0].result.spec
    if spec.run.trials == 1:
        return []
    parts = []
    for plant in spec.plants:
        runs = [o for o in outcomes if o.result.plant == plant]
        failed = Counter(c.id for o in runs for c in o.claims if c.passed is False)
        which = (
            "; failing: " + ", ".join(f"`{k}` in {v}" for k, v in failed.items()) if failed else ""
        )
        stopped = f" ({spec.run.trials - len(runs)} stopped)" * (len(runs) < spec.run.trials)
        parts.append(
            f"{plant}: {sum(o.passed for o in runs)} of {spec.run.trials} pass every claim"
            f"{stopped}{which}"
        )
    seeds = f"seeds {spec.run.seed} to {spec.run.seed + spec.run.trials - 1}"
    shown = sorted({o.result.seed for o in first_trials(outcomes)})
    return [
        f"{spec.run.trials} trials per plant ({seeds}); the table above and those below are "
        f"seed {' and '.join(map(str, shown))}'s. " + ". ".join(parts) + "."
    ]


def figures_of(outcomes: list[Outcome], out: Path) -> list[Path]:
    """One scenario's figures (one column per plant, its first trial) into ``out``, named after
    the scenario."""
    return write_figures(first_trials(outcomes), out, prefix=f"{outcomes[0].result.spec.name}-")


def write(
    groups: list[list[Outcome]],
    out: Path,
    suite: str,
    figures: bool = True,
    drawn: dict[str, list[Path]] | None = None,
    started: float | None = None,
    workers: int = 1,
    studies: list[Study] = (),
    stopped: list[dict] = (),
    batches: list[dict] = (),
) -> bool:
    """report.md, report.html (the same lines as a page, :mod:`page`), report.json and (unless not
    ``figures``) the figures into ``out``; returns whether every claim passed.

    Args:
        drawn: scenario name -> its figures, already drawn with ``figures_of`` (bench draws a
            scenario's as soon as its runs are in); the others are drawn here.
        started: ``time.perf_counter()`` when the suite started: the report gives its wall time
            on ``workers`` processes (those the pool ran), to the last figure.
        studies: degradation studies that have run: a section each after the scenarios'
            (measurements: they leave the suite's verdict to the scenarios' claims).
        stopped: the runs that diverged (scenario, plant, seed, error): listed, and failing.
        batches: the batch benchmark's rows (``throughput.batch_rows``), where it ran.
    """
    drawn = drawn or {}
    pngs = {
        (name := g[0].result.spec.name): drawn[name] if name in drawn else figures_of(g, out)
        for g in groups
        if figures
    }
    lines = [f"# formation-mj {__version__}: suite `{suite}`", ""]
    everything = [o for g in groups for o in g]
    wall_s = None if started is None else time.perf_counter() - started
    if wall_s is not None:
        lines += timing(everything, wall_s, workers, figures, studies)
    lines += verdicts_section(groups)
    data = []
    for outcomes in groups:
        name = outcomes[0].result.spec.name
        lines += scenario_section(
            first_trials(outcomes), pngs.get(name, []), out, trials_line(outcomes)
        )
        data.append({"scenario": name, "runs": [summary(o) for o in outcomes]})
    lines += tasks.comparison(everything)
    own = [g for g in groups if g[0].result.spec.task is None]  # a paper's tables: its own tasks
    for kind in dict.fromkeys(g[0].result.spec.law.kind for g in own):  # in suite order
        tables = PAPERS[kind].report_tables
        if tables is not None:
            lines += tables([g for g in own if g[0].result.spec.law.kind == kind])
    for study in studies:
        lines += study.section(out, figures, workers)
        (out / f"{study.spec.name}-sweep.json").write_text(
            json.dumps(study.record(), indent=1) + "\n"
        )
    lines += stopped_section(stopped)
    lines += throughput_section(everything)
    lines += batch_section(batches)
    passed = all(o.passed for o in everything) and not stopped
    lines.insert(2, f"All claims pass: **{'yes' if passed else 'no'}**.\n")
    (out / "report.md").write_text("\n".join(lines))
    plants, rows = promises(groups)
    headings = {f"{g[0].result.spec.name}: {g[0].result.spec.title}" for g in groups}
    page.write(out / "report.html", lines[0][2:], plants, rows, lines, headings)
    (out / "report.json").write_text(
        json.dumps(
            {
                "suite": suite,
                "version": __version__,
                "passed": passed,
                "wall_time_s": wall_s,
                "workers": workers,
                "scenarios": data,
                "degradation": [study.summary() for study in studies],
                "stopped": list(stopped),
                "throughput": [throughput.row(o) for o in everything],
                "batch_throughput": list(batches),
            },
            indent=2,
        )
        + "\n"
    )
    return passed
