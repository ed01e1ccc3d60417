"""Monte Carlo: a scenario over many seeds (and a grid of overrides), on a local process pool or
as Ray tasks (:class:`RayRunner`, on this machine or a cluster).

Each run is independent and seeded from its own root seed, so a sweep's rows are the same whatever
the number of workers, the backend, and the order in which they finish. Only claims and scalar
metrics travel back from the workers. A run that diverges or raises is a row with its error; the
sweep goes on. With a journal, every finished row is on disk as soon as it arrives, so an
interrupted sweep resumes with nothing lost and nothing run twice. A paper whose law is over a run
axis runs its jobs in chunks of at most ``CHUNK``, each chunk one batch (``runner.runs``) per plant
model and length.
"""

import collections
import contextlib
import itertools
import json
import logging
import multiprocessing
import os
import reprlib
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.pool import ExceptionWithTraceback, MaybeEncodingError
from pathlib import Path
from typing import TYPE_CHECKING, Any

from formation_mj import outputs, runner
from formation_mj import spec as spec_mod
from formation_mj.errors import FormationError, ScenarioError
from formation_mj.evaluate import check_names, json_safe, judge
from formation_mj.registry import PAPERS

if TYPE_CHECKING:
    from formation_mj.recording import RunResult

PLAN = "plan.json"  # what the sweep runs: resuming needs the same plan
JOURNAL = "runs.jsonl"  # one finished row per line, in the order they finished
# Most jobs in one work item of a paper that runs many runs as one: one batch (the engine splits a
# batch whose recording would not fit).
CHUNK = 256


@dataclass(frozen=True)
class Job:
    """One run of a sweep: its place in the sweep's order, and what it runs."""

    index: int
    scenario: str
    overrides: tuple[str, ...]
    plant: str
    seed: int
    duration: float | None


def grid_points(grid: list[str]) -> list[tuple[str, ...]]:
    """``KEY=V1,V2`` strings -> every combination of ``KEY=Vi`` overrides (one empty point if none)."""
    axes = []
    for text in grid:
        key, sep, values = text.partition("=")
        if not sep or not key.strip() or not values.strip():
            raise ScenarioError("--grid", text, "expected KEY=V1,V2,...")
        axes.append([f"{key}={v}" for v in values.split(",")])
    return [tuple(p) for p in itertools.product(*axes)] if axes else [()]


def _row(job: Job, result: "Callable[[], RunResult]") -> dict:
    """One row: the claims and metrics of the run ``result()`` returns, or its error (a row of a
    sweep is never lost)."""
    row = {"job": job.index, "seed": job.seed, "overrides": list(job.overrides)}
    try:
        outcome = judge(result())
    except Exception as exc:  # a diverging or failing run is a result of the sweep, not its end
        kind = "" if isinstance(exc, FormationError) else f"{type(exc).__name__}: "
        return {**row, "error": f"{kind}{exc}", "claims": [], "metrics": {}}
    return {
        **row,
        "error": None,
        "wall_time_s": outcome.result.wall_time_s,
        "claims": [c.as_dict() for c in outcome.claims],
        "metrics": outcome.metrics,
    }


def _one(job: Job) -> dict:
    """One job's row, run on its own."""
    return _row(
        job,
        lambda: runner.run(
            spec_mod.load(job.scenario, job.overrides, study=False),
            job.plant,
            seed=job.seed,
            duration=job.duration,
        ),
    )


def _batched_paper(job: Job) -> bool:
    """Whether a job's paper runs many runs as one (``PaperKind.batched``)."""
    return PAPERS[spec_mod.load(job.scenario, job.overrides, study=False).law.kind].batched


def _batched(jobs: list[Job]) -> "list[dict | None]":
    """The jobs' rows from batches (``runner.runs``), one per ``runner.key`` among them, each row
    made as its run ends (a batch's recordings do not outlive it); None for the jobs of a batch
    that could not be run as one (they then run one by one, each failing run a row with its own
    error)."""
    out: list = [None] * len(jobs)
    try:
        specs = {j.overrides: spec_mod.load(j.scenario, j.overrides, study=False) for j in jobs}
    except Exception:
        return out
    first = jobs[0]
    for group in runner.group(jobs, lambda j: runner.key(specs[j.overrides], j.plant, j.duration)):
        members = [jobs[i] for i in group]
        try:
            rows = runner.runs(
                [specs[j.overrides] for j in members], first.plant, [j.seed for j in members],
                first.duration, each=lambda r, x, m=members: _row(m[r], lambda: _raise(x)),
            )  # fmt: skip
        except Exception:
            continue
        for i, row in zip(group, rows, strict=True):
            out[i] = row
    return out


def _chunk(jobs: list[Job]) -> list[dict]:
    """The rows of consecutive jobs of one sweep (one scenario, plant and duration), in order: from
    batches where the paper runs many runs as one, else one by one."""
    rows = _batched(jobs)
    return [_one(job) if row is None else row for job, row in zip(jobs, rows, strict=True)]


def _raise(result: "RunResult | Exception") -> "RunResult":
    if isinstance(result, Exception):
        raise result
    return result


def chunks(jobs: list[Job], workers: int = 1) -> list[list[Job]]:
    """The jobs (in job order) as the work items of a sweep: consecutive jobs in batches of at
    most ``CHUNK``, and at least as many items as ``workers`` where there are jobs enough (so that
    none idles), where their paper runs many runs as one; else one job each. A batch's runs have
    the bits of their own runs, so how the jobs are cut changes no row.

    One job each without batching: a chunk's rows come back together, so chunks of slow runs
    would balance the workers worse, reach the journal in bursts and lose more work to a hard
    kill, for no saving.
    """
    if not jobs or not _batched_paper(jobs[0]):
        return [[job] for job in jobs]
    size = max(1, min(CHUNK, -(-len(jobs) // max(1, workers))))
    return [jobs[k : k + size] for k in range(0, len(jobs), size)]


def _quiet_worker() -> None:
    """Ctrl-C reaches the whole process group: the parent alone handles it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def plan(
    scenario: str,
    plant: str,
    seeds: list[int],
    overrides: tuple[str, ...] = (),
    grid: list[str] | None = None,
    duration: float | None = None,
) -> tuple[list[Job], dict]:
    """Every (grid point, seed) job, and the plan a journal must match to be resumed.

    Raises:
        ScenarioError: a bad scenario, override or grid, found before any run starts.
    """
    points = grid_points(grid or [])
    specs = []
    for point in points:  # validate every grid point up front: nothing runs on bad input
        try:
            s = spec_mod.load(scenario, (*overrides, *point), study=False)
        except ScenarioError as exc:  # a grid point is --grid's value, not --set's
            source = exc.source
            for text in point:
                source = source.replace(f"--set {text}", f"--grid {text}")
            raise ScenarioError(source, exc.key, exc.message) from None
        check_names(s)
        if plant not in s.plants:
            raise ScenarioError(s.source, "plants", f"plant {plant!r} is not offered here")
        runner.control_steps(s, plant, duration)
        # what runs, not how it is described: a new tag or note leaves the plan as it was
        specs.append({k: v for k, v in spec_mod.to_dict(s).items() if k not in DESCRIPTION})
    jobs = [
        Job(k, scenario, (*overrides, *p), plant, seed, duration)
        for k, (p, seed) in enumerate(itertools.product(points, seeds))
    ]
    record = {
        "plant": plant,
        "seeds": seeds,
        "overrides": list(overrides),
        "grid": list(grid or []),
        "duration": duration,
        "specs": specs,  # the scenario as each grid point runs it: a changed file is another plan
    }
    return jobs, json_safe(record)


DESCRIPTION = ("title", "tags", "notes")


def plan_domain(space, plant: str, points: list, first: int, seed_start: int,
                duration: float | None) -> list[Job]:  # fmt: skip
    """The jobs of a domain's drawn points (``Space.sample``), numbered from ``first``; job k
    runs with seed ``seed_start + k`` (its own noise, loss and jitter draws)."""
    return [
        Job(first + k, space.spec.source, space.overrides(x), plant, seed_start + first + k,
            duration)
        for k, x in enumerate(points)
    ]  # fmt: skip


class Journal:
    """Rows on disk as they finish: ``plan.json`` and ``runs.jsonl`` in a work folder."""

    def __init__(self, folder: Path, record: dict, resume: bool) -> None:
        self.folder = folder
        plan_file, journal = folder / PLAN, folder / JOURNAL
        if plan_file.exists():
            if not resume:
                raise FormationError(
                    f"--out: an interrupted sweep is kept in {folder}: add --resume to finish it, "
                    "or remove that folder"
                )
            if json.loads(plan_file.read_text(encoding="utf-8")) != record:
                raise FormationError(
                    f"--resume: the sweep kept in {folder} ran another plan (scenario, seeds, grid, "
                    "overrides, duration or plant differ)"
                )
        elif resume:
            raise FormationError(f"--resume: no interrupted sweep is kept in {folder}")
        else:
            folder.mkdir(parents=True)
            outputs.mark(folder)  # ours from the start: a later sweep may resume it, or replace it
            plan_file.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
            journal.touch()
            outputs.mark(folder)
        self.rows = {}
        if journal.exists():
            text = journal.read_text(encoding="utf-8")
            if text and not text.endswith("\n"):  # a line cut by a hard kill: drop it, redo its run
                text = text[: text.rfind("\n") + 1]
                journal.write_text(text, encoding="utf-8")
            for line in text.splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a hard kill: that run is redone
                    continue
                self.rows[row["job"]] = row
        self._file = journal.open("a", encoding="utf-8")

    def add(self, row: dict) -> None:
        """Append a finished row and flush it to disk."""
        self.rows[row["job"]] = row
        self._file.write(json.dumps(json_safe(row)) + "\n")
        self._file.flush()

    def kept(self) -> int:
        """The rows on disk, whole lines (what a resumed sweep keeps): a Ctrl-C may land between
        a row's count and its line, likelier while a batch's rows arrive together."""
        self._file.flush()
        text = (self.folder / JOURNAL).read_text(encoding="utf-8")
        return len({json.loads(line)["job"] for line in text.splitlines() if _whole(line)})

    def close(self) -> None:
        """Close the journal file."""
        self._file.close()


def _whole(line: str) -> bool:
    """Whether a journal line is a whole row (a hard kill may cut the last one)."""
    try:
        json.loads(line)
    except json.JSONDecodeError:
        return False
    return True


def execute(
    jobs: list[Job],
    workers: int,
    done: dict[int, dict] | None = None,
    on_row: Callable[[dict], None] | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: "RayRunner | None" = None,
) -> list[dict]:
    """Run the jobs not in ``done`` (on ``backend``, else on a pool of ``workers``); returns every
    row in job order.

    ``on_row`` sees each new row as it finishes; ``progress`` is called with (rows done, rows in
    all), once before the first run and after each row. On Ctrl-C the workers are stopped (the
    pending Ray tasks cancelled) and the KeyboardInterrupt goes on up; every row that had finished
    has been given to ``on_row``.
    """
    rows = dict(done or {})
    todo = [j for j in jobs if j.index not in rows]
    if progress is not None:
        progress(len(rows), len(jobs))
    with contextlib.closing(
        parallel(_chunk, chunks(todo, workers), workers, False, backend, _died)
    ) as results:
        for chunk in results:
            for row in chunk:
                row = json.loads(json.dumps(json_safe(row)))  # as the journal has it: inf -> null
                rows[row["job"]] = row
                if on_row is not None:
                    on_row(row)
                if progress is not None:
                    progress(len(rows), len(jobs))
    return [rows[j.index] for j in jobs]


def parallel(
    fn: Callable,
    items: list,
    workers: int,
    ordered: bool = True,
    backend: "RayRunner | None" = None,
    on_death: Callable[[Any, str], Any] | None = None,
) -> Iterator:
    """``fn`` over ``items`` as tasks of ``backend`` (a started :class:`RayRunner`), else on
    spawned worker processes (in this process for one worker or item), each result as soon as it
    is done (``ordered``: in the items' order).

    A worker process that dies (killed, out of memory, crashed) is noticed: the item it was
    running is retried once in a fresh worker, and an item whose worker dies again is
    ``on_death(item, why)`` (``why`` says how it died) while the other items go on. The workers
    ignore Ctrl-C; the parent's KeyboardInterrupt stops them all (cancels the tasks) before it
    goes up. An exception ``fn`` raises goes up too, in its item's place.

    Raises:
        FormationError: an item's worker died twice, and there is no ``on_death``.
    """
    if backend is not None:
        yield from backend.map(fn, items, ordered, on_death)
        return
    if workers <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    with Pool(fn, workers) as pool:
        yield from pool.map(fn, items, ordered, on_death)


class Pool:
    """Spawned worker processes that run ``fn`` and outlive one :meth:`map` (a falsifier's
    generations reuse them: a spawned worker's imports cost seconds); a ``backend`` of
    :func:`parallel` and :func:`execute`, as a started :class:`RayRunner` is."""

    def __init__(self, fn: Callable, workers: int) -> None:
        self.fn, self.workers = fn, workers
        self.context = multiprocessing.get_context("spawn")
        self.pool: list[_Worker] = []

    def __enter__(self) -> "Pool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Let the idle workers go (a worker waiting for work exits) and wait for them."""
        for w in self.pool:
            w.conn.close()
        for w in self.pool:
            w.reap()
        self.pool = []

    def map(self, fn: Callable, items: list, ordered: bool = True,
            on_death: Callable[[Any, str], Any] | None = None) -> Iterator:  # fmt: skip
        """``fn`` (the pool's own) over ``items``, as :func:`parallel` describes."""
        if fn is not self.fn:
            raise ValueError("a Pool runs the function it was made for")
        if self.workers <= 1 or (len(items) <= 1 and not self.pool):
            yield from map(fn, items)
            return
        context, pool = self.context, self.pool
        todo = collections.deque(enumerate(items))  # (index, item) not yet given to a worker
        died: dict[int, str] = {}  # item index -> how its first worker died
        finished: dict[int, tuple[bool, Any]] = {}  # ordered: (ok, value) waiting for earlier items
        first = 0
        try:
            for w in [w for w in pool if not w.process.is_alive()]:  # gone since the last map
                w.reap()
                pool.remove(w)
            while True:
                for w in pool:  # idle workers first (an earlier map's, or fed nothing yet)
                    if w.task is None and todo:
                        w.give(todo.popleft())
                while todo and len(pool) < min(self.workers, len(items)):
                    pool.append(_Worker(context, fn, todo.popleft()))
                if not any(w.task is not None for w in pool):
                    break
                ready = set(wait([w.conn for w in pool] + [w.process.sentinel for w in pool]))
                for w in [w for w in pool if w.conn in ready or w.process.sentinel in ready]:
                    task, reply = w.task, w.reply()
                    if reply is not None and task is not None:  # a result (its worker may die next)
                        w.task = None
                        if todo and w.process.sentinel not in ready:  # fed before it goes on
                            w.give(todo.popleft())
                    elif reply is None:  # the worker died: its item goes to a fresh one, or is lost
                        how = w.reap()
                        pool.remove(w)
                        if task is None:  # idle: a fresh one starts above where work waits
                            continue
                        k, item = task
                        if k not in died:
                            died[k] = how
                            pool.append(_Worker(context, fn, task))
                            continue
                        why = (
                            f"its worker process died ({died[k]}), and again on a retry in a fresh "
                            f"one ({how})"
                        )
                        if on_death is None:
                            raise FormationError(f"{reprlib.repr(item)}: {why}")
                        reply = (True, on_death(item, why))
                    if task is None:
                        continue
                    if not ordered:
                        yield _value(reply)
                        continue
                    finished[task[0]] = reply
                    while first in finished:
                        yield _value(finished.pop(first))
                        first += 1
        except BaseException:
            for w in pool:
                w.process.terminate()
            for w in pool:
                w.reap()
            self.pool = []
            raise


def _value(reply: tuple[bool, Any]) -> Any:
    """A worker's result, or the exception it sent back raised here."""
    ok, value = reply
    if not ok:
        raise value
    return value


class _Worker:
    """A spawned worker process of :func:`parallel`, one task (index, item) at a time over a pipe;
    started with its first task."""

    def __init__(self, context: Any, fn: Callable, task: tuple[int, Any]) -> None:
        # Workers are born ignoring Ctrl-C (an ignored signal stays ignored across exec, and
        # Python then installs no KeyboardInterrupt handler), so that a worker still importing
        # cannot print a traceback; _serve keeps it so.
        main = threading.current_thread() is threading.main_thread()  # signals: the main thread's
        parent = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            self.conn, there = context.Pipe()
            self.process = context.Process(target=_serve, args=(there, fn), daemon=True)
            self.process.start()
        finally:
            if main:
                signal.signal(signal.SIGINT, parent)
        there.close()
        self.task: tuple[int, Any] | None = None
        self.give(task)

    def give(self, task: tuple[int, Any]) -> None:
        """Send the worker its next task."""
        self.task = task
        with contextlib.suppress(OSError):  # a worker that died: its sentinel says so
            self.conn.send(task[1])

    def reply(self) -> tuple[bool, Any] | None:
        """What the worker sent back, or None where it died (its pipe closed)."""
        try:
            if self.conn.poll():
                return self.conn.recv()
        except (EOFError, OSError):
            pass
        return None

    def reap(self) -> str:
        """Wait for the worker's end (kill it after 10 s); how it ended."""
        self.process.join(10)
        if self.process.exitcode is None:
            self.process.kill()
            self.process.join()
        self.conn.close()
        code = self.process.exitcode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = "unknown"
            return f"killed by signal {-code}, {name}"
        return f"exit code {code}"


def _serve(conn: Connection, fn: Callable) -> None:
    """A worker of :func:`parallel`: ``fn`` of each item the parent sends, (ok, result or
    exception) sent back, until the parent closes the pipe."""
    _quiet_worker()
    while True:
        try:
            item = conn.recv()
        except EOFError:
            return
        try:
            reply = (True, fn(item))
        except Exception as exc:  # raised in the parent, with this traceback as its cause
            reply = (False, ExceptionWithTraceback(exc, exc.__traceback__))
        try:
            conn.send(reply)
        except Exception as exc:  # a result that does not pickle
            conn.send((False, MaybeEncodingError(exc, reply[1])))


def _died(jobs: list[Job], why: str) -> list[dict]:
    """The error rows of a work item of :func:`execute` whose worker process died twice."""
    where = (
        f" (running the {len(jobs)} runs of jobs {jobs[0].index}-{jobs[-1].index} as one batch)"
        if len(jobs) > 1
        else ""
    )
    return [
        {
            "job": job.index,
            "seed": job.seed,
            "overrides": list(job.overrides),
            "error": f"{why}{where}",
            "claims": [],
            "metrics": {},
        }
        for job in jobs
    ]


def sweep(
    scenario: str,
    plant: str,
    seeds: list[int],
    workers: int,
    overrides: tuple[str, ...] = (),
    grid: list[str] | None = None,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: "RayRunner | None" = None,
) -> list[dict]:
    """Run every (grid point, seed) pair, without a journal; returns one row per run, in job order.

    Raises:
        ScenarioError: a bad scenario, override or grid, found before any run starts.
    """
    jobs, _ = plan(scenario, plant, seeds, overrides, grid, duration)
    return execute(jobs, workers, progress=progress, backend=backend)


def record(scenario: str, plan_record: dict, rows: list[dict], pooled: str | None = None) -> dict:
    """``sweep.json``: the plan, the summary and every row, results alone (no wall times, no
    pool size), so that a resumed sweep, or bench's run of a study, writes the same file."""
    return json_safe(
        {
            "scenario": scenario,
            **plan_record,
            "summary": summarize(rows, pooled),
            "runs": [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows],
        }
    )


def summarize(rows: list[dict], pooled: str | None = None) -> list[dict]:
    """Per grid point and claim: pass rate with its 95 % Clopper-Pearson interval, the worst run
    (smallest margin) with its seed, and the runs that ended in an error (they have no claims).
    ``pooled``: every row is one point of that name (a domain's draws, each its own overrides),
    and a run that raised fails every claim."""
    from formation_mj.stats import clopper_pearson

    out = []
    key = (lambda r: (pooled,)) if pooled else (lambda r: tuple(r["overrides"]))
    for point, group in itertools.groupby(rows, key=key):
        group = list(group)
        errors = [r for r in group if r.get("error")]
        judged = [r for r in group if not r.get("error")]
        if not judged:
            out.append(
                {
                    "overrides": list(point),
                    "claim": None,
                    "passed": 0,
                    "runs": 0,
                    "interval": [0.0, 1.0],
                    "errors": len(errors),
                    "worst_margin": None,
                    "worst_measured": None,
                    "bound": None,
                    "worst_seed": None,
                    "first_error": errors[0]["error"],
                    "first_error_seed": errors[0]["seed"],
                }
            )
            continue
        for k, first in enumerate(judged[0]["claims"]):
            results = [(r["claims"][k], r["seed"]) for r in judged]
            checked = [(c, seed) for c, seed in results if c["passed"] is not None]
            # a null margin (not finite) is the worst: nothing says how far it is from its bound
            worst = min(checked, key=_margin, default=(None, None))
            out.append(
                {
                    "overrides": list(point),
                    "claim": first["id"],
                    "passed": (passed := sum(bool(c["passed"]) for c, _ in checked)),
                    # a domain's run that raised broke its promises: one run more, failed
                    "runs": (runs := len(checked) + len(errors) * bool(pooled)),
                    "interval": list(clopper_pearson(passed, runs)),
                    "errors": len(errors),
                    "worst_margin": worst[0]["margin"] if worst[0] else None,
                    "worst_measured": worst[0]["measured"] if worst[0] else None,
                    "bound": worst[0]["bound"] if worst[0] else None,
                    "worst_seed": worst[1],
                    "first_error": errors[0]["error"] if errors else None,
                    "first_error_seed": errors[0]["seed"] if errors else None,
                }
            )
    return out


def _margin(claim_seed: tuple[dict, int]) -> tuple[bool, float]:
    margin = claim_seed[0]["margin"]
    return (margin is not None, margin if margin is not None else 0.0)


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


# Ray retries a connection to a cluster for minutes by default (each try: the channel to the GCS,
# its pubsub channel, then the cluster's id, 5 s + 5 s + 30 s, twenty times over). A sweep tries
# once, each stage for this long [s]: about 3 x 3 + 1 s in all for an address nobody answers. The
# environment's own RAY_ variables of these knobs win.
RAY_CONNECT_TIMEOUT_S = 3
RAY_CONNECT_KNOBS = {
    "RAY_gcs_rpc_server_connect_timeout_s": RAY_CONNECT_TIMEOUT_S,  # the GCS channel, its pubsub
    "RAY_py_gcs_connect_timeout_s": RAY_CONNECT_TIMEOUT_S,  # the cluster's id
    "RAY_gcs_server_port_wait_time_s": 1,  # tries of the above (about a second between two)
}


@contextlib.contextmanager
def _stderr_silenced() -> Iterator[None]:
    """File descriptor 2 on /dev/null: Ray's core logs its start and its connection attempts there
    (and the processes it starts inherit it); what failed is said by the error raised."""
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


class RayRunner:
    """Tasks on Ray: a local instance of ``workers`` CPUs (on loopback) started here, or the cluster
    at ``address`` (whose nodes have formation-mj installed). A context manager: Ray is imported and
    started on entry, and shut down on exit, whatever ends the block.

    Raises (on entry):
        FormationError: Ray is not installed, or cannot be started or reached.
    """

    def __init__(self, workers: int, address: str | None = None) -> None:
        self.workers, self.address = workers, address
        self.cpus = workers  # the cluster's, once connected
        self._ray: Any = None
        self._remote: dict[Callable, Any] = {}

    @property
    def flag(self) -> str:
        """The flag that asked for Ray."""
        return "--ray" if self.address is None else "--ray-address"

    def __enter__(self) -> "RayRunner":
        if self.address is not None:
            for name, value in RAY_CONNECT_KNOBS.items():
                os.environ.setdefault(name, str(value))
        try:
            import ray
        except ImportError:
            raise FormationError(
                f"{self.flag}: Ray is not installed: pip install 'formation-mj[ray]'"
            ) from None
        self._ray = ray
        where = (
            "--ray: cannot start a local Ray instance"
            if self.address is None
            else f"--ray-address {self.address}: cannot reach a Ray cluster there"
        )
        try:
            with _stderr_silenced():
                if self.address is None:  # "local": a new instance, whatever RAY_ADDRESS says
                    ray.init(
                        address="local",
                        num_cpus=self.workers,
                        include_dashboard=False,
                        log_to_driver=False,
                        logging_level=logging.ERROR,
                        _node_ip_address="127.0.0.1",
                    )
                else:
                    ray.init(address=self.address, log_to_driver=False, logging_level=logging.ERROR)
            self.cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        except BaseException as exc:
            ray.shutdown()
            if not isinstance(exc, Exception):
                raise
            text = str(exc).strip().splitlines()
            raise FormationError(
                f"{where}: {type(exc).__name__}: {text[0] if text else ''}"
            ) from None
        return self

    def __exit__(self, *exc: object) -> None:
        self._ray.shutdown()

    def map(
        self,
        fn: Callable,
        items: Iterable,
        ordered: bool = True,
        on_death: Callable[[Any, str], Any] | None = None,
    ) -> Iterator:
        """``fn`` over ``items`` as Ray tasks, each result as soon as its task is done (``ordered``:
        in the items' order). At most two tasks per CPU are in flight: a Ctrl-C (any exception, or
        closing the iterator) cancels them. Ray retries a task whose worker process died once; an
        item whose worker died again is ``on_death(item, why)``, where there is one.

        Raises:
            FormationError: a task failed in Ray itself (its worker died twice, say).
        """
        ray = self._ray
        if fn not in self._remote:
            self._remote[fn] = ray.remote(max_retries=1)(fn)
        task = self._remote[fn]
        died = (ray.exceptions.WorkerCrashedError, ray.exceptions.OutOfMemoryError)
        todo, pending, finished, first = enumerate(items), {}, {}, 0
        try:
            while True:
                for k, item in itertools.islice(todo, max(0, 2 * self.cpus - len(pending))):
                    pending[task.remote(item)] = k, item
                if not pending:
                    return
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    k, item = pending.pop(ref)
                    try:
                        value = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        text = str(exc).strip().splitlines()
                        first_line = text[0] if text else str(exc)
                        if on_death is None or not isinstance(exc, died):
                            raise FormationError(
                                f"{self.flag}: a Ray task failed: {first_line}"
                            ) from None
                        value = on_death(
                            item,
                            "its worker process died, and again on Ray's retry "
                            f"({type(exc).__name__}: {first_line})",
                        )
                    if not ordered:
                        yield value
                        continue
                    finished[k] = value
                    while first in finished:
                        yield finished.pop(first)
                        first += 1
        finally:
            for ref in pending:
                ray.cancel(ref)
