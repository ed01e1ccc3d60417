"""Command line: ``formation-mj list | run | bench | sweep``.

One exit status for ``run``, ``bench`` and ``sweep`` (:data:`EXIT_STATUS`): 0 when every claim
that could be judged passed (n/a claims, those a shortened run ended before, do not fail a run),
1 when at least one failed or a run diverged, 2 on bad input (one line on stderr, before any
output is written), 130 when interrupted (one line; staged outputs removed, a sweep keeps its
finished runs for ``--resume``).
"""

import argparse
import contextlib
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from formation_mj.errors import DivergenceError, FormationError, ScenarioError

EXIT_STATUS = """exit status (run, bench, sweep):
  0    every claim that could be judged passed (n/a claims do not fail a run)
  1    at least one claim failed, or a run diverged (a degradation study's runs measure:
       they do not count)
  2    bad input: one line naming the file and key; nothing is written
  130  interrupted (Ctrl-C); nothing half-written is left"""

# Each command imports what it runs: ``list`` and ``--help`` start without NumPy, pydantic, MuJoCo,
# Pinocchio or matplotlib (a run imports matplotlib only to draw and rerun only to record).
if TYPE_CHECKING:
    from formation_mj import spec
    from formation_mj.recording import Outcome


class Progress:
    """A one-line progress bar on stderr, shown only on a terminal and once a run passes 2 s."""

    def __init__(self, label: str) -> None:
        self.label, self.start = label, time.perf_counter()
        self.enabled = sys.stderr.isatty()

    def __call__(self, fraction: float) -> None:
        elapsed = time.perf_counter() - self.start
        if not self.enabled or elapsed < 2.0:
            return
        bar = "#" * int(30 * fraction)
        eta = elapsed / max(fraction, 1e-9) - elapsed
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * fraction:5.1f}% eta {eta:5.0f} s")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


class SweepProgress:
    """A sweep's progress line on stderr (on a terminal, once the sweep passes 2 s): runs done / in
    all, runs per second and the time left, at this session's rate (a resumed sweep's kept runs do
    not count in it)."""

    def __init__(self, label: str) -> None:
        self.label, self.start = label, time.perf_counter()
        self.enabled = sys.stderr.isatty()
        self.kept: int | None = None

    def __call__(self, done: int, total: int) -> None:
        if self.kept is None:  # the first call, before any run
            self.kept = done
        elapsed = time.perf_counter() - self.start
        if not self.enabled or elapsed < 2.0:
            return
        rate = (done - self.kept) / elapsed
        left = f"{(total - done) / rate:.0f} s" if rate > 0 else "?"
        sys.stderr.write(
            f"\r{self.label} {done}/{total} runs, {rate:.3g} runs/s, {left} left\x1b[K"
        )
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def claims_table(outcome: "Outcome") -> str:
    """Plain-text table of a run's claims (with their robustness where an ensemble judged them)."""
    from formation_mj.fragility import label

    marked = any(c.robustness is not None for c in outcome.claims)
    rows = [("claim", "result", "measured", "bound", "margin", *("robustness",) * marked, "source")]
    for c in outcome.claims:
        result = {True: "PASS", False: "FAIL", None: "n/a"}[c.passed]
        rows.append(
            (c.id, result, f"{c.measured:.4g}", f"{c.bound:.4g}", f"{c.margin:+.4g}",
             *(label(c) or "n/a",) * marked, c.source)
        )  # fmt: skip
    cols = len(rows[0]) - 1
    widths = [max(len(r[k]) for r in rows) for k in range(cols)]
    return "\n".join(
        "  ".join(cell.ljust(w) for cell, w in zip(r[:cols], widths, strict=True)) + "  " + r[-1]
        for r in rows
    )


def cmd_list(_: argparse.Namespace) -> int:
    """Print the scenarios, built-in and external, as their files state them; an external paper
    that cannot be used is a line on stderr, and the others are listed."""
    from formation_mj import catalog
    from formation_mj.registry import PAPERS

    for s in catalog.entries(external=True):
        draws = ",".join(s.seed_draws) or "nothing"
        print(
            f"{s.name:24s} seed {s.seed}  plants {','.join(s.plants):13s} "
            f"tags {','.join(s.tags)}\n{'':24s} {s.section}\n{'':24s} its seed draws {draws}"
            + (f"\n{'':24s} a degradation study: {s.study}" if s.study else "")
            + (f"\n{'':24s} external: package {s.external}" if s.external else "")
        )
    for package, why in PAPERS.problems.items():
        print(f"formation-mj: external paper package {package}: {why}", file=sys.stderr)
    return 0


def cmd_new(args: argparse.Namespace) -> int:
    """Write a small working package of a paper of one's own; say how to install and run it."""
    from formation_mj import scaffold

    folder = Path(args.out if args.out is not None else args.name)
    scaffold.write(args.name, folder, args.team)
    print(
        f"wrote the package {args.name} in {folder}:\n"
        f"  pip install -e {folder}\n"
        f"  formation-mj list                           # {args.name}-consensus, external\n"
        f"  formation-mj run {args.name}-consensus --plant ideal\n"
        f"  formation-mj bench --suite task-circle      # beside the papers' laws on a task\n"
        f"  python -m pytest {folder / 'tests'}"
    )
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """The registry's invariants on one paper: a line per failure, exit 1 if any."""
    from formation_mj import check

    failures = check.check(args.name)
    for line in failures:
        print(f"formation-mj: check {args.name}: {line}", file=sys.stderr)
    files = len(check.scenario_files(args.name))
    verdict = f"{len(failures)} failure(s)" if failures else "every invariant holds"
    print(f"check {args.name}: {files} scenario file(s): {verdict}")
    return 1 if failures else 0


def _check_run_args(s: "spec.ScenarioSpec", args: argparse.Namespace) -> None:
    """Everything a run needs, checked before it starts (nothing is written on bad input)."""
    from formation_mj import outputs, runner
    from formation_mj.evaluate import check_names

    plant = getattr(args, "plant", None)
    if plant is not None and plant not in s.plants:
        raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
    for p in [plant] if plant is not None else s.plants:  # too short or too long, refused now
        runner.control_steps(s, p, args.duration)
    check_names(s)
    if args.out is not None:
        outputs.check_destination(args.out)
    if getattr(args, "rerun", None) is not None:
        outputs.check_recording(args.rerun)
    if getattr(args, "junit_xml", None) is not None:
        from formation_mj import junit

        outputs.check_recording(args.junit_xml, "--junit-xml", junit.HEAD, JUNIT)


def cmd_run(args: argparse.Namespace) -> int:
    """Run one scenario on one plant."""
    from formation_mj import outputs, runner, spec
    from formation_mj.evaluate import judge, summary
    from formation_mj.registry import PAPERS

    s = spec.load(args.scenario, args.set)
    _check_run_args(s, args)
    if args.fragility:  # its domain checked before the nominal run
        from formation_mj import domain

        if s.domain is None:
            raise ScenarioError(s.source, "domain", "--fragility moves a [domain]'s point: none")
        domain.Space(s, tuple(args.set), args.seed)
    if args.seed is not None and not runner.seed_draws(s):
        print(
            f"formation-mj: warning: --seed {args.seed} changes nothing: {s.name} draws nothing "
            "from its seed (fixed poses, no noise, no loss, no disturbance)",
            file=sys.stderr,
        )
    result = runner.run(
        s,
        args.plant,
        seed=args.seed,
        duration=args.duration,
        progress=Progress(f"{s.name} [{args.plant}]"),
    )
    outcome = judge(result)
    if args.fragility:  # K members a relative 1e-9 about the point as run
        outcome = _fragile(outcome, s, args.set, args.plant, args.fragility, args.duration)
    if args.out is not None:
        with outputs.staged(args.out) as folder:
            outputs.write_run(outcome, folder, figures=not args.no_figures)
    if args.rerun is not None or args.rerun_spawn:
        from formation_mj import rerun_sink  # imported only when asked for: rerun is a sink

        if args.rerun is not None:
            with outputs.staged_file(args.rerun) as path:
                rerun_sink.save(result, path)
        if args.rerun_spawn:
            rerun_sink.spawn(result)
    print(
        f"{s.name} on {result.plant}: {result.sim_time_s:g} s simulated in "
        f"{result.wall_time_s:.1f} s wall, {result.physics_steps} physics steps"
    )
    print(claims_table(outcome))
    for row in summary(outcome)["published"]:
        measured = row["measured"]
        shown = "n/a (the run ends too early)" if measured is None else f"{measured:.6g}"
        print(f"published: {row['quantity']}: paper {row['paper']}, measured {shown}")
    for label, keys in PAPERS[s.law.kind].report_rows:  # the paper's own cost rows, as in bench
        values = [outcome.metrics[k] for k in keys]
        if any(math.isfinite(v) for v in values):
            print(f"{label}: " + ", ".join("n/a" if math.isnan(v) else f"{v:.4g}" for v in values))
    return 0 if outcome.passed else 1


def _fragile(outcome: "Outcome", s: "spec.ScenarioSpec", overrides, plant: str, k: int,
             duration: float | None, workers: int | None = None) -> "Outcome":  # fmt: skip
    """The outcome with each claim's robustness over ``k`` members about its point."""
    from formation_mj import domain, fragility, sweep

    space = domain.Space(s, tuple(overrides), outcome.result.seed)
    rows = fragility.ensemble(space, plant, k, duration, workers or sweep.default_workers())
    return fragility.judged(outcome, rows)


def _bench_one(jobs: list[tuple[str, str, float | None, int]]) -> "list[Outcome | dict]":
    """Runs of a suite, judged (a scenario's trials on one plant: one batch); a run that diverged
    is its stop record (the suite goes on)."""
    from formation_mj import runner, spec
    from formation_mj.evaluate import judge

    name, plant, duration, _ = jobs[0]
    s = spec.load(name)
    seeds = [seed for *_, seed in jobs]
    try:
        results = runner.runs([s] * len(jobs), plant, seeds, duration, baseline=True)
    except DivergenceError:  # one run's set-up broke the batch: each run alone, as a sweep
        results = []
        for seed in seeds:
            try:
                results += runner.runs([s], plant, [seed], duration, baseline=True)
            except DivergenceError as exc:
                results.append(exc)
    out: list[Outcome | dict] = []
    for r, seed in zip(results, seeds, strict=True):
        if isinstance(r, DivergenceError):  # a result: the report lists it, and it fails the suite
            out.append({"scenario": name, "plant": plant, "seed": seed, "error": str(r)})
        elif isinstance(r, Exception):
            raise r
        else:
            out.append(judge(r))
    return out


def _bench_item(item: list[tuple]) -> list:
    """A bench work item: a scenario's trials on one plant (``_bench_one``), or its fragility
    ensemble (``("fragility", name, plant, duration, K)``: the members' rows, one batch)."""
    if item[0][0] != "fragility":
        return _bench_one(item)
    from formation_mj import domain, fragility, spec

    _, name, plant, duration, k = item[0]
    space = domain.Space(spec.load(name))
    return [{"fragility": (name, plant), "rows": fragility.ensemble(space, plant, k, duration)}]


def _bench_died(jobs: list[tuple], why: str) -> list[dict]:
    """The stop records of runs whose worker process died twice (see ``sweep.parallel``); an
    ensemble's is its members', each an error."""
    if jobs[0][0] == "fragility":  # no ensemble: its verdicts stay unmarked (said on stderr)
        _, name, plant, _, _ = jobs[0]
        print(f"formation-mj: {name} on {plant}: the fragility ensemble's worker {why}",
              file=sys.stderr, flush=True)  # fmt: skip
        return [{"fragility": (name, plant), "rows": []}]
    return [
        {"scenario": name, "plant": plant, "seed": seed, "error": why}
        for name, plant, _, seed in jobs
    ]


def _bench_line(outcome: "Outcome", done: int, total: int, start: float) -> None:
    r = outcome.result
    elapsed = time.perf_counter() - start
    # rough: the runs left take the mean time of those done (a suite's runs differ a lot)
    left = f", about {elapsed / done * (total - done):.0f} s left" if done < total else ""
    print(
        f"[{done}/{total}, {elapsed:.0f} s{left}] {r.spec.name} on {r.plant}"
        f"{f' (seed {r.seed})' * (r.spec.run.trials > 1)}: "
        f"{'all claims pass' if outcome.passed else 'CLAIMS FAIL'} ({r.wall_time_s:.1f} s wall)",
        flush=True,
    )


# The suite CI runs on every change: every paper on both plants, the shared tasks, each run
# SMOKE_SECONDS long (or one control period where that is longer), no ensembles, no benchmark.
SMOKE = "smoke"
SMOKE_SECONDS = 2.0


def cmd_bench(args: argparse.Namespace) -> int:
    """Run a suite on every plant its scenarios offer; exit 1 when a claim fails."""
    from formation_mj import catalog, degradation, outputs, report, runner, spec, sweep, throughput
    from formation_mj.registry import PAPERS

    entries = catalog.entries(
        external=True
    )  # the tags as the files state them; chosen ones validated
    known = {t for e in entries for t in e.tags}
    for tag in args.skip:  # a typo would silently run everything
        if tag not in known:
            raise ScenarioError("--skip", tag, "no built-in scenario carries this tag")
    names = [e.name for e in entries if args.suite in e.tags and not set(args.skip) & set(e.tags)]
    if not names:
        skipped = f" and none of {', '.join(args.skip)}" if args.skip else ""
        raise ScenarioError(
            "--suite", args.suite, f"no built-in scenario carries this tag{skipped}"
        )
    loaded = [spec.load(n) for n in names]
    for s in loaded:
        _check_run_args(s, args)
    if args.suite == "attack":
        return _bench_attack(loaded, args)
    smoke = args.suite == SMOKE and args.duration is None  # every paper, short: a run's health
    length = {s.name: args.duration for s in loaded}
    if smoke:
        length = {s.name: max(SMOKE_SECONDS, *(s.run.period(p) for p in s.plants)) for s in loaded}
    fragility = not (args.no_fragility or smoke)
    batch_benchmark = args.duration is None and not (args.no_batch_benchmark or smoke)
    # a scenario with a [degradation] table is its study: a sweep, planned (validated) now
    studies = [degradation.Study.of(s, args.duration) for s in loaded if s.degradation]
    specs = [s for s in loaded if not s.degradation]
    by_name = {s.name: s for s in specs}
    jobs = [
        (s.name, plant, length[s.name], s.run.seed + trial)
        for s in specs
        for plant in s.plants
        for trial in range(s.run.trials)
    ]
    # the longest first, so that none starts last: papers with a loop of their own (seed 004's
    # continuous law, seconds per simulated 10 ms), then the runs of most control periods
    cost = {
        (s.name, p): (
            PAPERS[s.law.kind].loop(s.law, p) is None,
            -runner.control_steps(s, p, length[s.name]),
        )
        for s in specs
        for p in s.plants
    }
    jobs.sort(key=lambda job: cost[job[:2]])
    # a scenario's trials on one plant are one work item (one batch where its paper batches)
    items = [list(g) for _, g in itertools.groupby(jobs, key=lambda job: job[:2])]
    # and its fragility ensemble another, beside it in the order (it costs K of its runs)
    marked = [s for s in specs if s.domain is not None] if fragility else []
    ensembles_of = {(s.name, p): [("fragility", s.name, p, length[s.name], s.domain.fragility)]
                    for s in marked for p in s.plants}  # fmt: skip
    items = [x for item in items for x in (item, ensembles_of.get(item[0][:2])) if x]
    workers = args.workers or sweep.default_workers()
    start = time.perf_counter()

    def group(s: "spec.ScenarioSpec") -> list["Outcome"]:  # a scenario's runs: plant, then seed
        return sorted(
            (o for o in done if o.result.spec.name == s.name),
            key=lambda o: (s.plants.index(o.result.plant), o.result.seed),
        )

    with outputs.staged(args.out) as folder:
        done: list[Outcome] = []
        left = {s.name: len(s.plants) * (s.run.trials + (s in marked)) for s in specs}
        ensembles: dict[tuple[str, str], list[dict]] = {}
        drawn: dict[str, list[Path]] = {}
        # independent runs, seeded from the files: the same bits whatever the pool size
        stopped: list[dict] = []
        finished = sweep.parallel(_bench_item, items, workers, False, on_death=_bench_died)
        for outcome in (o for item in finished for o in item):
            if isinstance(outcome, dict) and "fragility" in outcome:
                ensembles[outcome["fragility"]] = outcome["rows"]
                name, plant = outcome["fragility"]
                print(f"[fragility] {name} on {plant}: {len(outcome['rows'])} members",
                      flush=True)  # fmt: skip
            elif isinstance(outcome, dict):
                stopped.append(outcome)
                name = outcome["scenario"]
                print(f"formation-mj: {name} on {outcome['plant']} (seed {outcome['seed']}) "
                      f"stopped: {outcome['error']}", file=sys.stderr, flush=True)  # fmt: skip
            else:
                done.append(outcome)
                _bench_line(outcome, len(done) + len(stopped), len(jobs), start)
                name = outcome.result.spec.name
            left[name] -= 1
            runs = group(by_name[name])
            if not left[name] and not args.no_figures and runs:  # drawn while the pool runs
                drawn[name] = report.figures_of(runs, folder)
        for k, study in enumerate(studies, 1):
            print(f"[study {k}/{len(studies)}] {study.command}: {len(study.jobs)} runs", flush=True)
            study.run(workers)
            print(f"[study {k}/{len(studies)}] done in {study.wall_s:.0f} s wall", flush=True)
            raised = [r for r in study.rows if r["error"]]
            if raised:  # a study measures, but a run that raised must not pass unseen
                print(f"formation-mj: {study.spec.name}: {len(raised)} of {len(study.rows)} runs "
                      f"raised; seed {raised[0]['seed']} at {' '.join(raised[0]['overrides'])}: "
                      f"{raised[0]['error']}", file=sys.stderr, flush=True)  # fmt: skip
        batches = []
        if batch_benchmark:  # after the runs, alone
            print("[batch benchmark] many runs as one against batch size", flush=True)
            batches = throughput.batch_rows()
        done = [_marked(o, ensembles) for o in done]  # each first trial's verdicts, robust or not
        groups = [g for s in specs if (g := group(s))]  # a scenario whose every run stopped: none
        pool = min(workers, max(len(jobs), *(len(s.jobs) for s in studies), 1))  # as it ran
        passed = report.write(
            groups, folder, args.suite, not args.no_figures, drawn, start, pool, studies, stopped,
            batches,
        )  # fmt: skip
    if args.junit_xml is not None:  # every claim of every run, the stopped runs (no study's)
        from formation_mj import junit

        def where(name: str, plant: str, seed: int) -> str:
            return f"{name}.{plant}" + (f".seed{seed}" if by_name[name].run.trials > 1 else "")

        cases = [junit.case(where(r.spec.name, r.plant, r.seed), c.as_dict())
                 for g in groups for o in g for r in [o.result] for c in o.claims]  # fmt: skip
        cases += [junit.stopped(where(x["scenario"], x["plant"], x["seed"]), x["error"])
                  for x in stopped]  # fmt: skip
        _junit(args.junit_xml, args.suite, cases, time.perf_counter() - start)
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0 if passed else 1


def cmd_falsify(args: argparse.Namespace) -> int:
    """Search a scenario's domain for a point where a claim fails; exit 1 when one is found."""
    from formation_mj import domain, evaluate, falsify, outputs, spec, sweep

    s = spec.load(args.scenario, args.set)
    _check_run_args(s, args)
    if s.domain is None:
        raise ScenarioError(s.source, "domain", "this scenario declares no [domain] to search")
    ids = [c.id for c in s.claims]
    if s.domain.claims and not set(s.domain.claims) & set(ids):
        raise ScenarioError(s.source, "domain.claims", "names no claim of this file")
    claims = args.claim or s.domain.headline(ids)
    for c in claims:
        if c not in ids:
            raise ScenarioError(
                "--claim", c, f"no such claim in {s.name} (known: {', '.join(ids)})"
            )
    if args.resume and args.out is None:
        raise ScenarioError("--resume", "", "needs the --out of the interrupted falsify")
    optimizers = list(dict.fromkeys(args.optimizer or ["cma"]))
    space = domain.Space(s, tuple(args.set))
    if why := space.violations(space.shipped):
        raise ScenarioError(s.source, "domain", f"the shipped point is outside it: {why[0]}")
    workers = args.workers or sweep.default_workers()
    what = {k: v for k, v in spec.to_dict(s).items() if k not in sweep.DESCRIPTION}
    plan = evaluate.json_safe({
        "plant": args.plant, "claims": claims, "optimizers": optimizers, "budget": args.budget,
        "seed": args.seed, "population": args.population, "duration": args.duration,
        "overrides": list(args.set), "spec": what,
    })  # fmt: skip
    work = outputs.work_folder(args.out) if args.out is not None else None
    ray = args.ray or args.ray_address is not None
    backend = (
        sweep.RayRunner(workers, args.ray_address) if ray else sweep.Pool(sweep._chunk, workers)
    )
    start = time.perf_counter()
    with backend:
        journal = sweep.Journal(work, plan, args.resume) if work is not None else None
        finder = falsify.Falsifier(
            space, args.plant, args.duration, workers, backend, args.population,
            done=journal.rows if journal else None, on_row=journal.add if journal else None,
            progress=lambda line: print(line, flush=True),
        )  # fmt: skip
        searches = []
        try:
            for claim in claims:
                for optimizer in optimizers:
                    searches.append(finder.search(claim, optimizer, args.budget, args.seed))
        except KeyboardInterrupt:
            return _interrupted(journal)
        finally:
            if journal:
                journal.close()
    wall = time.perf_counter() - start
    print(f"{s.name} on {args.plant}: {finder.used} runs in {wall:.1f} s wall")
    print(falsify_table(searches))
    if journal is not None:
        folder = journal.folder
        record = {"scenario": s.name, **plan, "elements": space.names,
                  "low": space.low.tolist(), "high": space.high.tolist(),
                  "shipped": space.shipped.tolist(),
                  "searches": [x.as_dict() for x in searches]}  # fmt: skip
        (folder / "falsify.json").write_text(
            json.dumps(evaluate.json_safe(record), indent=1) + "\n"
        )
        if not args.no_figures:
            falsify.draw_search(searches, folder / "search.png")
        found = next((x for x in searches if x.found is not None), None)
        if found is not None:
            _replay(space, found, args, folder)
        outputs.install(folder, args.out)
    return 1 if any(x.found is not None for x in searches) else 0


def _replay(space, found, args: argparse.Namespace, folder: Path) -> None:
    """``counterexample.toml`` and its run's files: the file replayed, and checked to give the
    search's margin bit for bit (a run that diverged: the file, and the divergence again)."""
    from formation_mj import falsify, outputs

    path = folder / "counterexample.toml"
    outcome = falsify.replay(space, found, args.plant, args.duration, path)
    if outcome is not None:
        outputs.write_run(outcome, folder, figures=not args.no_figures)


def falsify_table(searches: list) -> str:
    """Plain-text table of a falsify's searches: runs to falsify, or the smallest margin."""
    lines = [f"{'claim':26s} {'optimizer':9s} {'runs':>6s}  result"]
    for x in searches:
        if x.found is not None:
            p = x.points[x.found]
            what = "diverged" if p["error"] else f"margin {p['margin']:+.4g}"
            result = f"falsified in {x.found + 1} runs ({what})"
        else:
            result = f"not falsified in {x.runs} runs (smallest margin {x.best['margin']:+.4g})"
        lines.append(f"{x.claim:26s} {x.optimizer:9s} {x.runs:6d}  {result}")
    return "\n".join(lines)


def _bench_attack(loaded: list, args: argparse.Namespace) -> int:
    """``bench --suite attack``: falsify every headline promise of the suite's domains with
    CMA-ES and the random baseline; exit 1 when one is falsified."""
    from formation_mj import attack, outputs, sweep
    from formation_mj.formatting import fmt

    specs = [s for s in loaded if s.domain is not None and s.domain.attack is not None]
    if not specs:
        raise ScenarioError("--suite", "attack", "no scenario of it has a [domain.attack] table")
    workers = args.workers or sweep.default_workers()
    start = time.perf_counter()
    with outputs.staged(args.out) as folder, sweep.Pool(sweep._chunk, workers) as pool:
        records = attack.run(specs, pool, workers, folder, not args.no_figures,
                             lambda line: print(line, flush=True))  # fmt: skip
        wall = time.perf_counter() - start
        runs = sum(e["runs"] for r in records for e in r["searches"].values())
        lines = [
            "# formation-mj: suite `attack`", "",
            f"Wall time: {wall:.0f} s for {runs} runs of {len(records)} promises on {workers} "
            f"worker{'s' * (workers > 1)}.", "",
            *attack.section(records, {s.name: s for s in specs}),
        ]  # fmt: skip
        falsified = any(e["falsified"] for r in records for e in r["searches"].values())
        if args.junit_xml is not None:  # each promise under each optimiser a test case
            cases = [
                {"classname": f"{r['scenario']}.{r['plant']}", "name": f"{r['claim']} [{opt}]",
                 **({"failure": f"falsified in {e['runs_to_falsify']} runs (margin "
                                f"{e['best_margin']}): {e.get('counterexample')}"}
                    if e["falsified"] else {})}
                for r in records for opt, e in r["searches"].items()
            ]  # fmt: skip
            _junit(args.junit_xml, "attack", cases, wall)
        lines.insert(2, f"Any promise falsified: **{'yes' if falsified else 'no'}**.\n")
        (folder / "report.md").write_text("\n".join(lines))
        (folder / "report.json").write_text(json.dumps(
            {"suite": "attack", "wall_time_s": wall, "workers": workers, "runs": runs,
             "falsified": falsified, "attack": records}, indent=2, default=str) + "\n")  # fmt: skip
    for r in records:
        cma, rnd = r["searches"]["cma"], r["searches"]["random"]
        say = ("falsified in {runs_to_falsify}", "not in {runs} (min {m})")
        print(f"{r['scenario']} [{r['plant']}] {r['claim']}: " + "; ".join(
            f"{e['optimizer']} " + (say[0] if e["falsified"] else say[1]).format(
                m=fmt(e["best_margin"]), **e) for e in (cma, rnd)))  # fmt: skip
    print(f"report: {Path(args.out) / 'report.md'}")
    return 1 if falsified else 0


JUNIT = "a JUnit report of formation-mj"


def _junit(path: str, suite: str, cases: list[dict], wall_s: float) -> None:
    """The JUnit report, written whole (staged beside its place)."""
    from formation_mj import junit, outputs

    with outputs.staged_file(path, "--junit-xml", junit.HEAD, JUNIT) as tmp:
        junit.write(tmp, suite, cases, wall_s)


def _marked(outcome: "Outcome", ensembles: dict) -> "Outcome":
    """A bench outcome with its verdicts' robustness, where it is its file's seed's run and its
    ensemble ran."""
    from formation_mj import fragility

    r = outcome.result
    rows = ensembles.get((r.spec.name, r.plant))
    if not rows or r.seed != r.spec.run.seed:
        return outcome
    return fragility.judged(outcome, rows)


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line, like every other bad input."""

    def error(self, message: str) -> None:
        self.exit(2, f"formation-mj: {message} (see formation-mj --help)\n")


def sweep_table(summary: list[dict]) -> str:
    """Plain-text table of a sweep's pass rates and worst cases, and of the runs that failed."""
    lines = [
        f"{'grid point':28s} {'claim':22s} {'pass':>9s}  {'95 % CI':>13s}  {'worst measured':>14s} "
        f"{'bound':>9s} {'margin':>10s}  seed"
    ]
    failed = {}
    for row in summary:
        point = " ".join(row["overrides"]) or "(as shipped)"
        if row["errors"]:
            failed[point] = row
        if row["claim"] is None:
            continue
        if row["runs"] == 0:
            lines.append(f"{point:28s} {row['claim']:22s} {'n/a':>9s}")
            continue
        measured, margin = (
            "n/a" if row[k] is None else format(row[k], f)
            for k, f in (("worst_measured", "14.4g"), ("worst_margin", "+10.3g"))
        )
        lo, hi = row["interval"]
        lines.append(
            f"{point:28s} {row['claim']:22s} {row['passed']:>4d}/{row['runs']:<4d}  "
            f"{f'[{lo:.3f}, {hi:.3f}]':>13s}  "
            f"{measured:>14s} {row['bound']:9.4g} {margin:>10s}  {row['worst_seed']}"
        )
    for point, row in failed.items():
        lines.append(
            f"{point}: {row['errors']} run(s) failed; seed {row['first_error_seed']}: "
            f"{row['first_error']}"
        )
    return "\n".join(lines)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a scenario over many seeds (and a grid), in parallel; print pass rates."""
    from formation_mj import degradation, outputs, runner, spec, sweep
    from formation_mj.registry import PAPERS

    s = spec.load(args.scenario, args.set)
    _check_run_args(s, args)
    if args.resume and args.out is None:
        raise ScenarioError("--resume", "", "needs the --out of the interrupted sweep")
    for text in (*args.grid, *args.set):  # a sweep's runs are its seeds and grid points
        if text.partition("=")[0].strip() == "run.trials":
            flag = "--grid" if text in args.grid else "--set"
            raise ScenarioError(flag, text, "run.trials is bench's; a sweep runs --seeds")
    if (args.seeds or 8) > 1 and not args.grid and not runner.seed_draws(s) and not _drawn(args):
        raise ScenarioError(
            "--seeds",
            "",
            f"{s.name} draws nothing from its seed (fixed poses, no noise, no loss, no "
            f"disturbance): {args.seeds or 8} seeds would be {args.seeds or 8} copies of one run",
        )
    workers = args.workers or sweep.default_workers()
    drawn = _domain_sweep(s, args)  # a domain's draws, or None
    if drawn is None:
        seeds = list(range(args.seed_start, args.seed_start + (args.seeds or 8)))
        jobs, plan = sweep.plan(
            args.scenario, args.plant, seeds, tuple(args.set), args.grid, args.duration
        )
    else:
        _, plan, rounds = drawn
        jobs = []
    if args.out is not None:
        work = outputs.work_folder(args.out)
    ray = args.ray or args.ray_address is not None
    local = sweep.Pool(sweep._chunk, workers) if drawn is not None else contextlib.nullcontext()
    # Ray starts (or is reached) before the work folder is made: a failure there writes nothing
    with sweep.RayRunner(workers, args.ray_address) if ray else local as backend:
        journal = None
        if args.out is not None:
            journal = sweep.Journal(work, plan, args.resume)
        start = time.perf_counter()
        try:
            progress = SweepProgress(f"sweep {s.name} [{args.plant}]")
            done = journal.rows if journal else {}
            if drawn is None:
                rows = sweep.execute(jobs, workers, done, journal.add if journal else None,
                                     progress, backend)  # fmt: skip
            else:  # in rounds: Wald's test stops as soon as it decides
                rows = []
                while (more := rounds(rows)) is not None:
                    jobs += more
                    rows = sweep.execute(jobs, workers, done, journal.add if journal else None,
                                         progress, backend)  # fmt: skip
                    done = {r["job"]: r for r in rows}
        except KeyboardInterrupt:
            return _interrupted(journal, len(jobs))
        finally:
            if journal:
                journal.close()
    wall = time.perf_counter() - start
    pooled = None if drawn is None else f"(domain, {len(rows)} points)"
    summary = sweep.summarize(rows, pooled)
    table = sweep_table(summary)
    if drawn is not None:
        table += "\n" + "\n".join(domain_verdicts(rows, plan))
    on = f"Ray ({backend.cpus} CPUs)" if ray else f"{workers} workers"
    print(f"{s.name} on {args.plant}: {len(rows)} runs on {on} in {wall:.1f} s wall")
    print(table)
    if journal is not None:
        folder = journal.folder
        record = sweep.record(s.name, plan, rows, pooled)
        (folder / "sweep.json").write_text(json.dumps(record, indent=1) + "\n")
        paper = PAPERS[s.law.kind]
        section = paper.sweep_report(rows, plan, folder) if paper.sweep_report else []
        section += degradation.section(rows, args.grid, folder)  # a one-axis grid: its curves
        (folder / "sweep.md").write_text(
            f"# Sweep of {s.name} on {args.plant}\n\n{len(rows)} runs, seeds "
            f"{rows[0]['seed']}..{rows[-1]['seed']}, {on}, {wall:.1f} s wall in the last "
            f"session.\n\n" + "\n".join(section) + f"\n```\n{table}\n```\n"
        )
        outputs.install(folder, args.out)
    if args.junit_xml is not None:
        from formation_mj import junit

        cases = []
        for r in rows:
            where = f"{s.name}.{args.plant}.seed{r['seed']}" + (
                f".point{r['job']}" if drawn is not None
                else "".join(f" {o}" for o in r["overrides"][len(args.set):])
            )  # fmt: skip
            if r["error"]:
                cases.append(junit.stopped(where, r["error"]))
            cases += [junit.case(where, c) for c in r["claims"]]
        _junit(args.junit_xml, f"sweep {s.name}", cases, wall)
    # a run that raised (it diverged) broke its promises as surely as a failing claim
    failed = any(r["error"] or any(c["passed"] is False for c in r["claims"]) for r in rows)
    return 1 if failed else 0


def _interrupted(journal, total: int | None = None) -> int:
    """Ctrl-C in a journalled command: one line on what is kept for --resume; status 130."""
    if journal is None:
        where = "no --out, nothing kept"
    else:
        of = f" of {total}" if total is not None else ""
        where = f"{journal.kept()}{of} runs kept in {journal.folder}; continue with --resume"
    print(f"formation-mj: interrupted: {where}", file=sys.stderr)
    return 130


def _drawn(args: argparse.Namespace) -> bool:
    """Whether a sweep draws its points from the scenario's domain."""
    return args.domain is not None or args.epsilon is not None or args.threshold is not None


def _domain_sweep(s: "spec.ScenarioSpec", args: argparse.Namespace):
    """(space, plan, rounds) of a sweep over a domain's draws, or None for a sweep of seeds and
    a grid: ``rounds(rows so far)`` yields the next jobs (all N at once, or Wald's rounds)."""
    import numpy as np

    from formation_mj import domain, evaluate, spec, stats, sweep

    if not _drawn(args):
        return None
    if args.grid:
        raise ScenarioError("--grid", args.grid[0], "--domain draws its points: no grid too")
    if args.seeds is not None:
        raise ScenarioError("--seeds", "", "--domain runs each point with its own seed")
    if (args.epsilon is None) != (args.delta is None):
        raise ScenarioError("--epsilon", "", "--epsilon and --delta go together")
    space = domain.Space(s, tuple(args.set))
    if why := space.violations(space.shipped):
        raise ScenarioError(s.source, "domain", f"the shipped point is outside it: {why[0]}")
    eps = args.epsilon if args.epsilon is not None else stats.EPSILON
    delta = args.delta if args.delta is not None else stats.DELTA
    n = args.domain
    if n is None:
        n = stats.okamoto(eps, delta)
    what = {k: v for k, v in spec.to_dict(s).items() if k not in sweep.DESCRIPTION}
    plan = evaluate.json_safe({
        "plant": args.plant, "domain": n, "epsilon": args.epsilon, "delta": args.delta,
        "threshold": args.threshold, "seed_start": args.seed_start, "overrides": list(args.set),
        "duration": args.duration, "spec": what,
    })  # fmt: skip
    rng = np.random.default_rng(np.random.SeedSequence(args.seed_start, spawn_key=(0x444F4D,)))
    step = n if args.threshold is None else stats.ROUND  # the same rounds on every machine
    drawn = [0]

    def next_round(rows: list[dict]) -> "list | None":
        """The next round's jobs, or None: all N drawn, or (a threshold) every claim decided."""
        if drawn[0] >= n or (args.threshold is not None and _decided(rows, plan)):
            return None
        count = min(step, n - drawn[0])  # each point checked with the seed it runs with
        seeds = range(args.seed_start + drawn[0], args.seed_start + drawn[0] + count)
        points = space.sample(rng, count, list(seeds))
        jobs = sweep.plan_domain(space, args.plant, points, drawn[0], args.seed_start,
                                 args.duration)  # fmt: skip
        drawn[0] += len(points)
        return jobs

    return space, plan, next_round


def _decided(rows: list[dict], plan: dict) -> bool:
    """Whether Wald's test has decided every claim that the runs so far could judge (a claim
    they all leave n/a, its window after a shortened run's end, never holds the sweep up)."""
    tests = [t for t in _tests(rows, plan).values() if t.runs]
    return bool(tests) and all(t.decision is not None for t in tests)


def _tests(rows: list[dict], plan: dict) -> dict:
    """Wald's test of each claim over the rows (a run that raised fails every claim; an n/a
    claim is no evidence)."""
    from formation_mj import stats

    eps = plan["epsilon"] if plan["epsilon"] is not None else stats.EPSILON
    delta = plan["delta"] if plan["delta"] is not None else stats.DELTA
    ids = next((r["claims"] for r in rows if not r["error"]), [])
    tests = {c["id"]: stats.SPRT(plan["threshold"], eps, delta) for c in ids}
    for r in sorted(rows, key=lambda r: r["job"]):  # in draw order, each test stopped where
        for claim, test in tests.items():  # it decides (Wald's test as run)
            if test.decision is not None:
                continue
            if r["error"]:
                test.add(False)
            elif (c := next(c for c in r["claims"] if c["id"] == claim))["passed"] is not None:
                test.add(c["passed"])
    return tests


def domain_verdicts(rows: list[dict], plan: dict) -> list[str]:
    """What a domain sweep supports, per claim: the pass rate's 95 % Clopper-Pearson interval;
    with --epsilon/--delta, Okamoto's statement; with --threshold, Wald's decision. A run that
    raised fails every claim here."""
    from formation_mj import stats

    lines = []
    if plan["threshold"] is not None:
        for claim, test in _tests(rows, plan).items():
            lines.append(f"{claim}: {test.verdict()}")
        return lines
    ids = next((r["claims"] for r in rows if not r["error"]), [])
    for c in ids:
        results = [False if r["error"] else next(x for x in r["claims"] if x["id"] == c["id"])
                   ["passed"] for r in rows]  # fmt: skip
        judged = [v for v in results if v is not None]
        k, m = sum(judged), len(judged)
        p = k / m if m else float("nan")
        lo, hi = stats.clopper_pearson(k, m)
        line = (f"{c['id']}: {k}/{m} pass over the domain, P(pass) = {p:.4g}, 95 % "
                f"Clopper-Pearson [{lo:.4g}, {hi:.4g}]")  # fmt: skip
        if plan["epsilon"] is not None:
            e, d = plan["epsilon"], plan["delta"]
            enough = m >= stats.okamoto(e, d)
            line += (f"; P(pass) in [{p - e:.4g}, {p + e:.4g}] with confidence {1 - d:g} (Okamoto)"
                     if enough else f"; {m} judged runs are fewer than Okamoto's "
                     f"{stats.okamoto(e, d)} for epsilon {e:g}, delta {d:g}")  # fmt: skip
        lines.append(line)
    return lines


def _duration(text: str) -> float:
    """A simulated time [s]: finite, positive, at most schema.MAGNITUDE."""
    from formation_mj.schema import MAGNITUDE

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or not 0 < value <= MAGNITUDE:
        raise argparse.ArgumentTypeError(f"must be a finite time in (0, {MAGNITUDE:g}] s: {text}")
    return value


def _count(low: int, high: int) -> Callable[[str], int]:
    """An integer flag in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low}, {high}]: {text}")
        return value

    return parse


def _path(text: str) -> str:
    """A destination path: not empty."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path names nothing")
    return text


def _address(text: str) -> str:
    """A Ray cluster's address: not empty."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty address names no Ray cluster")
    return text


def _fraction(text: str) -> float:
    """A number in (0, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1): {text}")
    return value


SEED = _count(0, 2**63 - 1)
WORKERS = _count(1, 1024)


def parser() -> argparse.ArgumentParser:
    """The argument parser."""
    p = _Parser(
        prog="formation-mj",
        description=__doc__.splitlines()[0],
        epilog=EXIT_STATUS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("list", help="named scenarios, their papers, plants and tags")
    n = sub.add_parser("new", help="write a small working package of a law of one's own")
    n.add_argument("name", help="the paper's name: its package's and its [law] kind's")
    n.add_argument(
        "--team", choices=["mobile", "arms", "track"], default="mobile", help="the robots it drives"
    )
    n.add_argument("--out", type=_path, default=None, help="its folder (default: ./NAME)")
    c = sub.add_parser("check", help="the registry's invariants on one paper, built-in or external")
    c.add_argument("name", help="the paper's name (the kind of its scenarios' [law] table)")
    judged = {"epilog": EXIT_STATUS, "formatter_class": argparse.RawDescriptionHelpFormatter}
    r = sub.add_parser("run", help="run one scenario headless and print its claims", **judged)
    r.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    r.add_argument("--plant", choices=["ideal", "mujoco"], default="mujoco")
    r.add_argument("--seed", type=SEED, default=None)
    r.add_argument("--duration", type=_duration, default=None, help="simulated seconds")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value (validated like the file)",
    )
    r.add_argument("--out", type=_path, help="folder for summary.json, trajectory.npz, figures")
    r.add_argument("--rerun", type=_path, metavar="FILE.rrd", help="write a rerun recording")
    r.add_argument("--no-figures", action="store_true", help="write the numbers, draw nothing")
    r.add_argument("--rerun-spawn", action="store_true", help="open the rerun viewer")
    r.add_argument(
        "--fragility", type=_count(2, 256), default=None, metavar="K",
        help="judge each verdict on K runs a relative 1e-9 about the point ([domain]): robust or "
        "fragile k/K",
    )  # fmt: skip
    b = sub.add_parser(
        "bench", help="run a suite headless on every plant; write a report", **judged
    )
    b.add_argument("--suite", default="paper", help="scenario tag selecting the suite")
    b.add_argument("--out", type=_path, default="reports")
    b.add_argument("--duration", type=_duration, default=None, help="shorten every run (smoke)")
    b.add_argument("--workers", type=WORKERS, default=None, help="processes (default: the cores)")
    b.add_argument("--no-figures", action="store_true", help="the report's numbers, no figures")
    b.add_argument(
        "--no-batch-benchmark",
        action="store_true",
        help="leave out the report's batch benchmark (a --duration run leaves it out too)",
    )
    b.add_argument(
        "--junit-xml",
        type=_path,
        metavar="FILE",
        help="also a JUnit XML report: each claim of each run a test case",
    )
    b.add_argument(
        "--no-fragility",
        action="store_true",
        help="leave out the fragility ensembles ([domain].fragility runs a relative 1e-9 about "
        "each scenario's point) that mark each verdict robust or fragile",
    )
    b.add_argument(
        "--skip",
        action="append",
        default=[],
        metavar="TAG",
        help="leave out the suite's scenarios carrying TAG (e.g. seed-004)",
    )
    w = sub.add_parser(
        "sweep", help="Monte Carlo over seeds (and a grid of overrides), in parallel", **judged
    )
    w.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    w.add_argument("--plant", choices=["ideal", "mujoco"], default="ideal")
    w.add_argument("--seeds", type=_count(1, 100_000), default=None, help="number of seeds (8)")
    w.add_argument("--seed-start", type=_count(0, 2**63 - 100_001), default=0)
    w.add_argument("--workers", type=WORKERS, default=None, help="processes (default: the cores)")
    w.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    w.add_argument("--duration", type=_duration, default=None, help="simulated seconds")
    w.add_argument("--out", type=_path, help="folder for sweep.json and sweep.md")
    w.add_argument(
        "--junit-xml",
        type=_path,
        metavar="FILE",
        help="also a JUnit XML report: each claim of each run a test case",
    )
    w.add_argument(
        "--domain",
        type=_count(1, 1_000_000),
        default=None,
        metavar="N",
        help="N points drawn from the scenario's [domain], each its own seed: pass "
        "rates with 95 %% Clopper-Pearson intervals",
    )
    w.add_argument(
        "--epsilon",
        type=_fraction,
        default=None,
        metavar="E",
        help="with --delta: N by Okamoto's bound, P(pass) within E",
    )
    w.add_argument(
        "--delta",
        type=_fraction,
        default=None,
        metavar="D",
        help="with --epsilon: the confidence 1 - D",
    )
    w.add_argument("--threshold", type=_fraction, default=None, metavar="P0",
                   help="Wald's SPRT of P(pass) >= P0 (indifference +-E, errors D; 0.05 each "
                   "unless given), stopping as soon as it decides (at most N runs)")  # fmt: skip
    w.add_argument(
        "--resume", action="store_true", help="finish the interrupted sweep kept for --out"
    )
    w.add_argument(
        "--ray",
        action="store_true",
        help="run as Ray tasks, on a local Ray instance of --workers CPUs (pip install '.[ray]')",
    )
    w.add_argument(
        "--ray-address",
        type=_address,
        metavar="ADDRESS",
        help="run as Ray tasks on the Ray cluster at ADDRESS (host:port; implies --ray)",
    )
    f = sub.add_parser(
        "falsify", help="search a scenario's [domain] for a point where a claim fails",
        epilog=FALSIFY_STATUS, formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    f.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    f.add_argument("--plant", choices=["ideal", "mujoco"], default="ideal")
    f.add_argument(
        "--claim",
        action="append",
        default=[],
        metavar="ID",
        help="a claim to falsify (repeat; default: the domain's headline claims)",
    )
    f.add_argument("--budget", type=_count(1, 1_000_000), default=200, help="runs per search")
    f.add_argument(
        "--optimizer",
        action="append",
        choices=["cma", "random"],
        default=None,
        help="cma (default) or random (the baseline); repeat for both",
    )
    f.add_argument(
        "--population",
        type=_count(2, 4096),
        default=128,
        help="runs per generation, split among the workers as batches (default 128)",
    )
    f.add_argument("--seed", type=SEED, default=0, help="the search's seed")
    f.add_argument("--duration", type=_duration, default=None, help="simulated seconds")
    f.add_argument("--workers", type=WORKERS, default=None, help="processes (default: the cores)")
    f.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    f.add_argument(
        "--out",
        type=_path,
        help="folder for counterexample.toml, falsify.json, "
        "search.png and the counterexample's run",
    )
    f.add_argument("--no-figures", action="store_true", help="write the numbers, draw nothing")
    f.add_argument("--resume", action="store_true", help="finish the falsify kept for --out")
    f.add_argument("--ray", action="store_true", help="run as Ray tasks on --workers CPUs here")
    f.add_argument("--ray-address", type=_address, metavar="ADDRESS",
                   help="run as Ray tasks on the Ray cluster at ADDRESS (implies --ray)")  # fmt: skip
    return p


FALSIFY_STATUS = """exit status (falsify):
  0    not falsified within the budget
  1    falsified: a run inside the domain failed a claim (or diverged)
  2    bad input: one line naming the file and key; nothing is written
  130  interrupted (Ctrl-C); --out keeps the finished runs for --resume"""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``formation-mj`` console script."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # usage errors (one line, status 2) and --help (status 0)
        return int(exc.code or 0)
    commands = {"list": cmd_list, "new": cmd_new, "check": cmd_check, "run": cmd_run,
                "bench": cmd_bench, "sweep": cmd_sweep, "falsify": cmd_falsify}  # fmt: skip
    try:
        return commands[args.command](args)
    except DivergenceError as exc:  # the law or the plant broke down: a result, not bad input
        print(f"formation-mj: {exc}", file=sys.stderr)
        return 1
    except FormationError as exc:
        print(f"formation-mj: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: outputs are staged, so nothing half-written is left
        print("formation-mj: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
