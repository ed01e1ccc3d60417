"""Command line: ``formation-mj list | run | bench``.

Every FormationError becomes one line on stderr and exit status 2, before any output is written.
"""

import argparse
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

from formation_mj import outputs, report, spec, sweep
from formation_mj.errors import FormationError, ScenarioError
from formation_mj.evaluate import check_names, json_safe, judge, summary
from formation_mj.recording import Outcome
from formation_mj.runner import run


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


def claims_table(outcome: Outcome) -> str:
    """Plain-text table of a run's claims."""
    rows = [("claim", "result", "measured", "bound", "margin", "source")]
    for c in outcome.claims:
        result = {True: "PASS", False: "FAIL", None: "n/a"}[c.passed]
        rows.append(
            (c.id, result, f"{c.measured:.4g}", f"{c.bound:.4g}", f"{c.margin:+.4g}", c.source)
        )
    widths = [max(len(r[k]) for r in rows) for k in range(5)]
    return "\n".join(
        "  ".join(cell.ljust(w) for cell, w in zip(r[:5], widths, strict=True)) + "  " + r[5]
        for r in rows
    )


def cmd_list(_: argparse.Namespace) -> int:
    """Print the built-in scenarios."""
    for name in spec.builtin_names():
        s = spec.load(name)
        print(
            f"{s.name:24s} seed {s.paper.seed}  plants {','.join(s.plants):13s} "
            f"tags {','.join(s.tags)}\n{'':24s} {s.paper.section}"
        )
    return 0


def _check_run_args(s: spec.ScenarioSpec, args: argparse.Namespace) -> None:
    """Everything a run needs, checked before it starts (nothing is written on bad input)."""
    if getattr(args, "seed", None) is not None and args.seed < 0:
        raise ScenarioError("--seed", "", "must be a non-negative integer")
    if args.duration is not None and args.duration < max(s.run.period(p) for p in s.plants):
        raise ScenarioError("--duration", "", f"must be at least one control period of {s.name}")
    check_names(s)
    if args.out:
        outputs.check_destination(Path(args.out))
    rrd = getattr(args, "rerun", None)
    if rrd and not Path(rrd).expanduser().resolve().parent.is_dir():
        raise ScenarioError("--rerun", rrd, "its folder does not exist")


def cmd_run(args: argparse.Namespace) -> int:
    """Run one scenario on one plant."""
    s = spec.load(args.scenario, args.set)
    _check_run_args(s, args)
    result = run(
        s,
        args.plant,
        seed=args.seed,
        duration=args.duration,
        progress=Progress(f"{s.name} [{args.plant}]"),
    )
    outcome = judge(result)
    if args.out:
        with outputs.staged(Path(args.out)) as folder:
            outputs.write_run(outcome, folder)
    if args.rerun or args.rerun_spawn:
        from formation_mj import rerun_sink  # imported only when asked for: rerun is a sink

        if args.rerun:
            rerun_sink.save(result, args.rerun)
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
    return 0


def _bench_one(job: tuple[str, str, float | None]) -> Outcome:
    name, plant, duration = job
    return judge(run(spec.load(name), plant, duration=duration))


def _bench_line(outcome: Outcome) -> None:
    r = outcome.result
    print(
        f"{r.spec.name} on {r.plant}: {'all claims pass' if outcome.passed else 'CLAIMS FAIL'}"
        f" ({r.wall_time_s:.1f} s wall)",
        flush=True,
    )


def cmd_bench(args: argparse.Namespace) -> int:
    """Run a suite on every plant its scenarios offer; exit 1 when a claim fails."""
    names = [n for n in spec.builtin_names() if args.suite in spec.load(n).tags]
    if not names:
        raise ScenarioError("--suite", args.suite, "no built-in scenario carries this tag")
    specs = [spec.load(n) for n in names]
    for s in specs:
        _check_run_args(s, args)
    jobs = [(s.name, plant, args.duration) for s in specs for plant in s.plants]
    workers = min(args.workers or sweep.default_workers(), len(jobs))
    with outputs.staged(Path(args.out)) as folder:
        done: list[Outcome] = []
        if workers <= 1:
            for name, plant, duration in jobs:
                s = next(x for x in specs if x.name == name)
                progress = Progress(f"{name} [{plant}]")
                done.append(judge(run(s, plant, duration=duration, progress=progress)))
                _bench_line(done[-1])
        else:  # independent runs, seeded from the files: the same bits whatever the pool size
            with multiprocessing.get_context("spawn").Pool(workers) as pool:
                for outcome in pool.imap(_bench_one, jobs):
                    done.append(outcome)
                    _bench_line(outcome)
        groups = [[o for o in done if o.result.spec.name == s.name] for s in specs]
        passed = report.write(groups, folder, args.suite)
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0 if passed else 1


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line, like every other bad input."""

    def error(self, message: str) -> None:
        self.exit(2, f"formation-mj: {message} (see formation-mj --help)\n")


def sweep_table(summary: list[dict]) -> str:
    """Plain-text table of a sweep's pass rates and worst cases."""
    lines = [
        f"{'grid point':28s} {'claim':22s} {'pass':>9s}  {'worst measured':>14s} "
        f"{'bound':>9s} {'margin':>10s}  seed"
    ]
    for row in summary:
        point = " ".join(row["overrides"]) or "(as shipped)"
        if row["runs"] == 0:
            lines.append(f"{point:28s} {row['claim']:22s} {'n/a':>9s}")
            continue
        lines.append(
            f"{point:28s} {row['claim']:22s} {row['passed']:>4d}/{row['runs']:<4d}  "
            f"{row['worst_measured']:14.4g} {row['bound']:9.4g} {row['worst_margin']:+10.3g}  "
            f"{row['worst_seed']}"
        )
    return "\n".join(lines)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a scenario over many seeds (and a grid), in parallel; print pass rates."""

    s = spec.load(args.scenario, args.set)
    _check_run_args(s, args)
    if args.seeds < 1 or args.seed_start < 0:
        raise ScenarioError("--seeds", "", "need at least one seed, starting at 0 or above")
    workers = args.workers or sweep.default_workers()
    seeds = list(range(args.seed_start, args.seed_start + args.seeds))
    start = time.perf_counter()
    rows = sweep.sweep(
        args.scenario,
        args.plant,
        seeds,
        workers,
        tuple(args.set),
        args.grid,
        args.duration,
        progress=Progress(f"sweep {s.name} [{args.plant}]"),
    )
    wall = time.perf_counter() - start
    summary = sweep.summarize(rows)
    table = sweep_table(summary)
    print(f"{s.name} on {args.plant}: {len(rows)} runs on {workers} workers in {wall:.1f} s wall")
    print(table)
    if args.out:
        with outputs.staged(Path(args.out)) as folder:
            record = {
                "scenario": s.name,
                "plant": args.plant,
                "seeds": seeds,
                "workers": workers,
                "wall_time_s": wall,
                "summary": summary,
                "runs": rows,
            }
            (folder / "sweep.json").write_text(json.dumps(json_safe(record), indent=1) + "\n")
            (folder / "sweep.md").write_text(
                f"# Sweep of {s.name} on {args.plant}\n\n{len(rows)} runs, seeds "
                f"{seeds[0]}..{seeds[-1]}, {workers} workers, {wall:.1f} s wall.\n\n"
                f"```\n{table}\n```\n"
            )
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser."""
    p = _Parser(prog="formation-mj", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("list", help="named scenarios, their papers, plants and tags")
    r = sub.add_parser("run", help="run one scenario headless and print its claims")
    r.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    r.add_argument("--plant", choices=["ideal", "mujoco"], default="mujoco")
    r.add_argument("--seed", type=int, default=None)
    r.add_argument("--duration", type=float, default=None, help="simulated seconds")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value (validated like the file)",
    )
    r.add_argument("--out", help="folder for summary.json, trajectory.npz and figures")
    r.add_argument("--rerun", metavar="FILE.rrd", help="write a rerun recording")
    r.add_argument("--rerun-spawn", action="store_true", help="open the rerun viewer")
    b = sub.add_parser("bench", help="run a suite headless on every plant; write a report")
    b.add_argument("--suite", default="paper", help="scenario tag selecting the suite")
    b.add_argument("--out", default="reports")
    b.add_argument("--duration", type=float, default=None, help="shorten every run (smoke tests)")
    b.add_argument("--workers", type=int, default=0, help="processes (default: the cores)")
    w = sub.add_parser(
        "sweep", help="Monte Carlo over seeds (and a grid of overrides), in parallel"
    )
    w.add_argument("scenario", help="built-in scenario name or path to a scenario .toml")
    w.add_argument("--plant", choices=["ideal", "mujoco"], default="ideal")
    w.add_argument("--seeds", type=int, default=8, help="number of seeds")
    w.add_argument("--seed-start", type=int, default=0)
    w.add_argument("--workers", type=int, default=0, help="processes (default: the cores)")
    w.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    w.add_argument("--duration", type=float, default=None, help="simulated seconds")
    w.add_argument("--out", help="folder for sweep.json and sweep.md")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``formation-mj`` console script."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # usage errors (one line, status 2) and --help (status 0)
        return int(exc.code or 0)
    commands = {"list": cmd_list, "run": cmd_run, "bench": cmd_bench, "sweep": cmd_sweep}
    try:
        return commands[args.command](args)
    except FormationError as exc:
        print(f"formation-mj: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (| head): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
