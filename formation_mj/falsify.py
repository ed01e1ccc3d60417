"""Falsification: a search of a scenario's domain for a point where a promise fails.

A claim's margin is its robustness degree (the falsification literature's: positive holds,
negative fails, its size says by how much). The search minimises it over the domain's unit cube
(:class:`~formation_mj.domain.Space`) with CMA-ES (the ``cma`` package, ask/tell, bounded) or,
as the baseline at the same budget, uniform random sampling; each generation's population runs
as the jobs of a sweep (one batch per worker where the paper batches). A candidate outside the
domain's hypotheses is drawn again before it runs (as ``cma``'s ``ask_and_eval`` does), so every
run is of a point inside. The search stops at the first run that fails the claim (or diverges),
or when the budget is spent. Same seed, same search: the optimisers draw from the seed alone,
and the runs' bits depend on their points alone.
"""

import json
import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from formation_mj import runner
from formation_mj import spec as spec_mod
from formation_mj.domain import Space
from formation_mj.errors import DivergenceError, FormationError
from formation_mj.evaluate import json_safe, judge
from formation_mj.sweep import Job, execute

OPTIMIZERS = ("cma", "random")
# CMA-ES's initial step in the unit cube: a third of each range, from the shipped point.
SIGMA0 = 0.3
# What a run whose claim could not be judged (n/a) counts as for CMA-ES: no evidence either way,
# so the worst value of its generation (it moves the search away from there).
NOT_JUDGED = math.inf


def margin_of(row: dict, claim: str) -> float:
    """A run's margin of ``claim``: -inf where the run diverged or the claim failed with no
    finite margin, +inf where the claim could not be judged (n/a)."""
    if row.get("error"):
        return -math.inf
    c = next((c for c in row["claims"] if c["id"] == claim), None)
    if c is None:
        raise FormationError(f"run {row['job']} has no claim {claim!r}")
    if c["passed"] is None:
        return NOT_JUDGED
    if c["margin"] is None:
        return -math.inf if c["passed"] is False else math.inf
    return float(c["margin"])


def fails(row: dict, claim: str) -> bool:
    """Whether a run falsifies ``claim``: the claim failed, or the run diverged."""
    if row.get("error"):
        return True
    return any(c["id"] == claim and c["passed"] is False for c in row["claims"])


@dataclass
class Search:
    """One search: a claim, an optimiser, and everything it ran.

    Attributes:
        claim, optimizer, budget: what was searched, how, with how many runs at most.
        points: every run, in order: its values, its overrides, its margin, its row.
        generations: per generation, the runs used so far, the best margin so far and the
            optimiser's state.
        found: the index in ``points`` of the first run that falsified the claim, or None.
    """

    claim: str
    optimizer: str
    budget: int
    points: list[dict] = field(default_factory=list)
    generations: list[dict] = field(default_factory=list)
    found: int | None = None

    @property
    def runs(self) -> int:
        """Runs used."""
        return len(self.points)

    @property
    def best(self) -> dict:
        """The run of the smallest margin."""
        return min(self.points, key=lambda p: p["margin"])

    def as_dict(self) -> dict:
        """``falsify.json``'s entry."""
        return {
            "claim": self.claim,
            "optimizer": self.optimizer,
            "budget": self.budget,
            "runs": self.runs,
            "falsified": self.found is not None,
            "runs_to_falsify": None if self.found is None else self.found + 1,
            "best_margin": self.best["margin"] if self.points else None,
            "generations": self.generations,
            "points": self.points,
        }


class Falsifier:
    """Searches of one scenario's domain on one plant, their runs numbered across searches (the
    journal's job indices, so that an interrupted falsify resumes as a sweep does).

    Args:
        space: the domain.
        plant: where the runs run; duration: their length [s] (None: the file's).
        workers: the pool's size; backend: a started pool or RayRunner (``sweep.execute``).
        population: the runs of one generation.
        done: rows kept by a journal, by job index; on_row: each new row as it finishes.
        progress: a line per generation.
    """

    def __init__(self, space: Space, plant: str, duration: float | None, workers: int,
                 backend=None, population: int = 16, done: dict | None = None,
                 on_row: Callable[[dict], None] | None = None,
                 progress: Callable[[str], None] | None = None) -> None:  # fmt: skip
        self.space, self.plant, self.duration = space, plant, duration
        self.workers, self.backend, self.population = workers, backend, population
        self.done, self.on_row, self.progress = dict(done or {}), on_row, progress
        self.used = 0  # job indices handed out, across searches

    def run(self, points: list[np.ndarray]) -> list[dict]:
        """The rows of the points' runs (kept ones from the journal)."""
        jobs = []
        for values in points:
            overrides = self.space.overrides(values)
            jobs.append(
                Job(self.used, self.space.spec.source, overrides, self.plant, self.space.seed,
                    self.duration)
            )  # fmt: skip
            kept = self.done.get(self.used)
            if kept is not None and kept["overrides"] != list(overrides):
                raise FormationError(
                    f"--resume: the journal's run {self.used} is of another point: the search "
                    "does not repeat itself (another version of the scenario or of formation-mj?)"
                )
            self.used += 1
        return execute(jobs, self.workers, self.done, self.on_row, backend=self.backend)

    def search(self, claim: str, optimizer: str, budget: int, seed: int) -> Search:
        """Search for a point where ``claim`` fails, with ``optimizer``, in at most ``budget``
        runs, from ``seed``."""
        if optimizer not in OPTIMIZERS:
            raise ValueError(f"unknown optimizer {optimizer!r}")
        out = Search(claim, optimizer, budget)
        # each claim its own streams: a second claim's search does not repeat the first's points
        streams = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(claim.encode()),))
        ask_tell = _CMA(self.space, self.population, streams) if optimizer == "cma" else None
        rng = np.random.default_rng(streams.spawn(1)[0])
        while out.runs < budget:
            n = min(self.population, budget - out.runs)
            if ask_tell is not None:
                units = ask_tell.ask()[:n]
            else:
                units = [self.space.unit(self.space.inside(lambda: rng.uniform(size=self.space.dim)))
                         for _ in range(n)]  # fmt: skip
            values = [self.space.values(u) for u in units]
            rows = self.run(values)
            for u, x, row in zip(units, values, rows, strict=True):
                margin = margin_of(row, claim)
                out.points.append(
                    {"run": len(out.points) + 1, "values": x.tolist(), "unit": list(map(float, u)),
                     "overrides": row["overrides"], "margin": margin,
                     "falsified": fails(row, claim), "error": row.get("error"),
                     "job": row["job"]}
                )  # fmt: skip
                if out.found is None and fails(row, claim):
                    out.found = len(out.points) - 1
            best = min(p["margin"] for p in out.points)
            state = ask_tell.state() if ask_tell is not None else {}
            out.generations.append({"generation": len(out.generations) + 1, "runs": out.runs,
                                    "best_margin": best, **state})  # fmt: skip
            if self.progress is not None:
                self.progress(
                    f"falsify {claim} [{optimizer}] generation {len(out.generations)}: "
                    f"{out.runs}/{budget} runs, best margin {best:+.4g}"
                    + (" (falsified)" if out.found is not None else "")
                )
            if out.found is not None or n < self.population:
                break
            if ask_tell is not None:
                ask_tell.tell([margin_of(r, claim) for r in rows])
        return out


class _CMA:
    """CMA-ES over the unit cube from the shipped point, its candidates resampled into the
    domain's hypotheses, restarted from a point drawn inside when it has converged. Its normal
    draws come from the search's own stream (``cma``'s ``randn`` option), not numpy's global
    generator, so that nothing else in the process moves the search."""

    def __init__(self, space: Space, population: int, streams: np.random.SeedSequence) -> None:
        import cma  # the optimiser's package, loaded when asked for

        self.cma, self.space, self.population = cma, space, population
        self.streams = streams
        self.restarts = 0
        self.asked: list[np.ndarray] = []  # the generation's candidates, as cma gave them
        self.es = self._start(space.unit(space.shipped))

    def _start(self, x0: np.ndarray):
        own = self.streams.spawn(1)[0]  # a new stream at each (re)start
        rng = np.random.default_rng(own)
        self.rng = rng
        seed = int(own.generate_state(1)[0]) or 1  # what cma seeds numpy's global one with
        options = {"bounds": [0.0, 1.0], "popsize": self.population, "verbose": -9,
                   "seed": seed, "randn": lambda *shape: rng.standard_normal(shape),
                   "tolfun": 0.0, "tolflatfitness": 1000}  # fmt: skip
        return self.cma.CMAEvolutionStrategy(list(map(float, x0)), SIGMA0, options)

    def ask(self) -> list[np.ndarray]:
        """A generation, each candidate inside the domain (drawn again where it is not): their
        points of the unit cube (those cma gave are kept, to be told as given)."""
        if self.es.stop():  # converged on a margin that holds: start again elsewhere
            self.restarts += 1
            x0 = self.space.unit(self.space.inside(lambda: self.rng.uniform(size=self.space.dim)))
            self.es = self._start(x0)
        self.asked = [self._inside(x) for x in self.es.ask()]
        return list(self.asked)

    def _inside(self, x) -> np.ndarray:
        """The candidate ``x`` if it is inside the domain, else the first of cma's redraws
        that is, as cma gave it."""
        kept = []

        def draw() -> np.ndarray:
            kept.append(np.asarray(x) if not kept else np.asarray(self.es.ask(1)[0]))
            return kept[-1]

        self.space.inside(draw)
        return kept[-1]

    def tell(self, margins: list[float]) -> None:
        """The generation's margins (n/a or inf: past its worst), for the candidates asked."""
        finite = [m for m in margins if math.isfinite(m)]
        worst = max(finite, default=1.0)
        f = [m if math.isfinite(m) else worst + abs(worst) + 1.0 for m in margins]
        self.es.tell(self.asked, f)

    def state(self) -> dict:
        """What ``falsify.json`` keeps of the optimiser after a generation."""
        return {
            "mean": [float(v) for v in self.es.mean],
            "sigma": float(self.es.sigma),
            "restarts": self.restarts,
        }


def counterexample(space: Space, point: dict, plant: str, duration: float | None) -> str:
    """The TOML of a scenario file that states the scenario whole at ``point`` (one of a
    search's ``points``): ``formation-mj run FILE --plant P`` (with the search's ``--duration``)
    replays its run bit for bit."""
    import tomli_w

    tables = spec_mod.raw(space.spec.source, tuple(point["overrides"]))
    tables["name"] = f"{space.spec.name}-counterexample"
    tables["run"]["seed"] = space.seed
    replay = f"formation-mj run FILE --plant {plant}" + (
        f" --duration {duration!r}" if duration is not None else ""
    )
    tables["notes"] = (
        f"A counterexample found by formation-mj falsify in the [domain] of {space.spec.name} "
        f"(replay: {replay}): the scenario as shipped, with these overrides:\n"
        + "\n".join(f"  --set {o}" for o in point["overrides"])
        + f"\n\n{tables.get('notes', '')}"
    )
    return tomli_w.dumps(tables)


def replay(space: Space, search: "Search", plant: str, duration: float | None, path):
    """Write the search's counterexample to ``path`` and run that file: its outcome, or None
    where the point's run diverged and the file's run diverged too (at the same step).

    Raises:
        FormationError: the file's run does not give the search's margin bit for bit (or the
            search's divergence): a bug of formation-mj's, to be reported.
    """
    point = search.points[search.found]
    path.write_text(counterexample(space, point, plant, duration), encoding="utf-8")
    try:
        outcome = judge(runner.run(spec_mod.load(str(path)), plant, duration=duration))
        claims = [c.as_dict() for c in outcome.claims]
        row = {"job": 0, "error": None, "claims": json.loads(json.dumps(json_safe(claims)))}
    except DivergenceError as exc:  # as the search's row has it
        outcome, row = None, {"job": 0, "error": str(exc), "claims": []}
    again = margin_of(row, search.claim)
    if again != point["margin"] or bool(row["error"]) != bool(point["error"]):
        raise FormationError(
            f"{path.name} replays {search.claim} with margin {again!r} (error {row['error']!r}),"
            f" not the search's {point['margin']!r} (error {point['error']!r}): please report this"
        )
    return outcome


def draw_search(searches: list[Search], path) -> None:
    """``search.png``: each search's best margin so far against the runs it used."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    claims = list(dict.fromkeys(s.claim for s in searches))
    fig, axes = plt.subplots(1, len(claims), figsize=(6 * len(claims), 4.2), squeeze=False)
    for ax, claim in zip(axes[0], claims, strict=True):
        for s in (s for s in searches if s.claim == claim):
            margins = np.array([p["margin"] for p in s.points], dtype=float)
            best = np.minimum.accumulate(np.where(np.isnan(margins), np.inf, margins))
            best = np.where(np.isfinite(best), best, np.nan)
            runs = np.arange(1, len(best) + 1)
            ax.step(runs, best, where="post", label=f"{s.optimizer}"
                    + (f" (falsified in {s.found + 1})" if s.found is not None else ""))  # fmt: skip
        ax.axhline(0.0, color="k", lw=0.8, ls="--")
        ax.set(xlabel="runs", ylabel="smallest margin so far", title=claim)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
