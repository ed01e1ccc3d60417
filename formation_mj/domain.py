"""A scenario's ``[domain]``: the set its paper's promise is stated over, as a box of scenario
values that points are drawn from, searched in and perturbed about.

A point is a value for every element of the domain (a variable whose key has ``*`` segments is one
element per row it spans). It becomes ``--set`` overrides (:meth:`Space.overrides`), so a point runs
wherever a sweep's job runs, and a file written from it replays the same bits. A point is inside the
domain when its values are in their ranges, the scenario validates with them (the paper's config
checks its gains), the robots start ``min_separation`` apart, and the paper's own check of its
theorem's hypotheses (``PaperKind.hypotheses``) finds nothing: a point outside is never a
counterexample.
"""

import copy
from dataclasses import dataclass

import numpy as np

from formation_mj import plants
from formation_mj import spec as spec_mod
from formation_mj.errors import FormationError, ScenarioError
from formation_mj.registry import PAPERS
from formation_mj.runner import seed_streams
from formation_mj.schema import ScenarioSpec
from formation_mj.spec import check_keys, expand, inline, tables

# Draws of a sample that may fall outside the hypotheses before the domain is called empty.
TRIES = 1000
# The relative size of a fragility member's move about the shipped point.
FRAGILITY = 1e-9


@dataclass(frozen=True)
class Element:
    """One number of a domain point.

    Attributes:
        variable: the index of its variable in ``[domain].variables``.
        name: ``name`` or ``name[i]`` (i: the rows its ``*`` segments span, 0-based).
        path: where it sits in the scenario's tables (``spec.to_dict``'s keys and indices).
        prefix: the length of the path up to its first ``*`` (the list set whole), or the path's.
        integer: the scenario holds an integer there.
    """

    variable: int
    name: str
    path: tuple
    prefix: int
    integer: bool


class Space:
    """A scenario's domain as a box: its elements, their ranges and shipped values, and the
    check that a point is inside.

    Args:
        spec: the scenario (with the overrides the command was given).
        overrides: those overrides (``--set``), which every point's run repeats.
        seed: the root seed of the runs (a team placed at random: its shipped rows are this
            seed's draw).

    Raises:
        ScenarioError: the scenario has no domain, a key names nothing, or the shipped point is
            outside its ranges (naming ``domain.variables.K``).
    """

    def __init__(self, spec: ScenarioSpec, overrides: tuple[str, ...] = (),
                 seed: int | None = None) -> None:  # fmt: skip
        if spec.domain is None:
            raise ScenarioError(spec.source, "domain", "this scenario declares no [domain]")
        self.spec, self.overrides_given = spec, tuple(overrides)
        self.seed = spec.run.seed if seed is None else seed
        self.team = plants.team(PAPERS[spec.law.kind].team)
        drawn = None
        if spec.robots.random is not None:
            drawn = self.team.initial_state(spec.robots, seed_streams(self.seed))
        self.tree = tables(spec, drawn)
        elements, low, high, log, base = [], [], [], [], []
        check_keys(spec)
        for k, v in enumerate(spec.domain.variables):
            paths = expand(self.tree, v.key)
            for path, prefix in paths:
                value = _at(self.tree, path)
                rows = [p for p, part in zip(path, v.key.split("."), strict=True) if part == "*"]
                name = v.name + "".join(f"[{i}]" for i in rows)
                elements.append(Element(k, name, path, prefix, isinstance(value, int)))
                lo, hi = (value + v.low, value + v.high) if v.offset else (v.low, v.high)
                if not lo <= value <= hi:
                    raise ScenarioError(
                        spec.source, f"domain.variables.{k}",
                        f"the shipped {'.'.join(map(str, path))} = {value:g} is outside "
                        f"[{lo:g}, {hi:g}]",
                    )  # fmt: skip
                low.append(lo)
                high.append(hi)
                log.append(v.distribution == "log-uniform")
                base.append(float(value))
        self.elements = tuple(elements)
        self.low, self.high = np.array(low), np.array(high)
        self.log, self.shipped = np.array(log, dtype=bool), np.array(base)

    @property
    def dim(self) -> int:
        """The number of elements of a point."""
        return len(self.elements)

    @property
    def names(self) -> list[str]:
        """Every element's name, in point order."""
        return [e.name for e in self.elements]

    def values(self, unit: np.ndarray) -> np.ndarray:
        """A point of the unit cube -> its values (log-uniform elements uniform in their log);
        integer elements rounded."""
        u = np.clip(np.asarray(unit, dtype=float), 0.0, 1.0)
        lin = self.low + u * (self.high - self.low)
        with np.errstate(all="ignore"):  # the log of a linear element's range: not used
            logs = np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        x = np.where(self.log, logs, lin)
        ints = np.array([e.integer for e in self.elements], dtype=bool)
        return np.where(ints, np.round(x), x)

    def unit(self, values: np.ndarray) -> np.ndarray:
        """Values -> their point of the unit cube (the inverse of :meth:`values`)."""
        x = np.asarray(values, dtype=float)
        lin = (x - self.low) / (self.high - self.low)
        with np.errstate(all="ignore"):
            logs = (np.log(x) - np.log(self.low)) / (np.log(self.high) - np.log(self.low))
        return np.where(self.log, logs, lin)

    def overrides(self, values: np.ndarray) -> tuple[str, ...]:
        """The ``--set`` overrides that run the point (after the command's own): a list spanned
        by ``*`` is set whole (the rows a random team drew place it there instead)."""
        heads: dict[tuple, object] = {}  # the value each override sets, from a copy of its own
        for e, x in zip(self.elements, values, strict=True):
            head, rest = e.path[: e.prefix], e.path[e.prefix :]
            value = int(x) if e.integer else float(x)
            if not rest:
                heads[head] = value
                continue
            if head not in heads:
                heads[head] = copy.deepcopy(_at(self.tree, head))
            _put(heads[head], rest, value)
        sets = (f"{'.'.join(map(str, head))}={inline(v)}" for head, v in heads.items())
        # a point is one run (bench's trials are seeds of the file's draws, which it states)
        trials = ("run.trials=1",) if self.spec.run.trials > 1 else ()
        return (*self.overrides_given, *sets, *trials)

    def load(self, values: np.ndarray) -> ScenarioSpec:
        """The scenario at a point (validated as a file with those overrides would be).

        Raises:
            ScenarioError: the scenario refuses a value (a gain its paper's check rejects).
        """
        return spec_mod.load(self.spec.source, self.overrides(values), study=False)

    def violations(self, values: np.ndarray, seed: int | None = None) -> list[str]:
        """Why a point is outside the domain (empty: inside): a value out of its range, a value
        the scenario refuses, robots that start closer than ``min_separation``, and the paper's
        own hypotheses (``PaperKind.hypotheses(spec, initial state)``), its start drawn with
        ``seed`` (jitter, random phases; default the space's)."""
        x = np.asarray(values, dtype=float)
        out = [
            f"{e.name} = {v:g} outside [{lo:g}, {hi:g}]"
            for e, v, lo, hi in zip(self.elements, x, self.low, self.high, strict=True)
            if not lo - 1e-12 * abs(lo) <= v <= hi + 1e-12 * abs(hi)
        ]
        if out or (out := self._starts(x)):
            return out
        try:
            s = self.load(x)
        except ScenarioError as exc:
            return [f"the scenario refuses it: {exc.key}: {exc.message}"]
        return hypotheses(s, self.team, self.seed if seed is None else seed)

    def _starts(self, values: np.ndarray) -> list[str]:
        """The generic start checks on the poses a point states, before the scenario is loaded
        (most candidates a search redraws fail here); none where the run moves them (jitter)."""
        robots = self.tree["robots"]
        if self.spec.robots.team != "mobile" or robots.get("jitter"):
            return []
        rows = [list(r) for r in robots["initial_poses"]]
        for e, x in zip(self.elements, values, strict=True):
            if e.path[:2] == ("robots", "initial_poses") and len(e.path) == 4:
                rows[e.path[2]][e.path[3]] = x
        return starts(self.spec.domain, rows)

    def sample(self, rng: np.random.Generator, n: int, seeds: list[int] | None = None):
        """``n`` points drawn from the domain's distribution: each element uniform (or
        log-uniform) over its range, points outside the hypotheses drawn again (so the
        distribution is that one restricted to the domain); point k's start checked as drawn
        with ``seeds[k]`` (the seed its run runs with; default the space's).

        Raises:
            FormationError: the hypotheses reject ``TRIES`` draws in a row.
        """
        seeds = [self.seed] * n if seeds is None else seeds
        return [self.inside(lambda: rng.uniform(size=self.dim), seed) for seed in seeds]

    def inside(self, draw, seed: int | None = None) -> np.ndarray:
        """The values of the first unit-cube point ``draw()`` gives that is inside (its start
        drawn with ``seed``).

        Raises:
            FormationError: none of ``TRIES`` draws is.
        """
        why: list[str] = []
        for _ in range(TRIES):
            values = self.values(draw())
            if not (why := self.violations(values, seed)):
                return values
        raise FormationError(
            f"{self.spec.source}: domain: {TRIES} draws in a row are outside its hypotheses "
            f"(the last: {why[0]}): the domain is (nearly) empty"
        )

    def perturbed(self, rng: np.random.Generator, k: int, relative: float = FRAGILITY):
        """``k`` points each moved from the shipped one by a relative ``relative`` per element
        (uniform in [-relative, relative], within the element's range: its paper may refuse
        beyond; an integer element and a zero stay as shipped)."""
        ints = np.array([e.integer for e in self.elements], dtype=bool)
        moved = (self.shipped * (1 + relative * rng.uniform(-1, 1, ints.size)) for _ in range(k))
        return [np.where(ints, self.shipped, np.clip(x, self.low, self.high)) for x in moved]


def hypotheses(spec: ScenarioSpec, team, seed: int) -> list[str]:
    """Why a scenario's start breaks its domain's hypotheses: robots closer than
    ``min_separation`` or outside ``within``, and its paper's own check."""
    state = team.initial_state(spec.robots, seed_streams(seed))
    out = starts(spec.domain, state) if spec.robots.team == "mobile" else []
    check = PAPERS[spec.law.kind].hypotheses
    if check is not None:
        out += list(check(spec, state))
    return out


def starts(d, poses) -> list[str]:
    """Why mobile robots' starts (N, 3) break a domain's ``min_separation`` or ``within``."""
    out = []
    xy = np.asarray(poses, dtype=float)[:, :2]
    if d.min_separation > 0:
        gaps = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        gaps[np.diag_indices(len(xy))] = np.inf
        if (closest := gaps.min()) < d.min_separation:
            i, j = np.unravel_index(gaps.argmin(), gaps.shape)
            out.append(f"R{i + 1} and R{j + 1} start {closest:.4g} m apart, below "
                       f"domain.min_separation = {d.min_separation:g} m")  # fmt: skip
    if (region := d.within) is not None:
        r = np.hypot(*(xy - np.array(region.center)).T)
        for i in np.flatnonzero((r < region.radius_min) | (r > region.radius_max)):
            out.append(f"R{i + 1} starts {r[i]:.4g} m from {tuple(region.center)}, outside "
                       f"domain.within [{region.radius_min:g}, {region.radius_max:g}] m")  # fmt: skip
    return out


def _at(tree, path: tuple):
    for p in path:
        tree = tree[p]
    return tree


def _put(tree, path: tuple, value) -> None:
    _at(tree, path[:-1])[path[-1]] = value
