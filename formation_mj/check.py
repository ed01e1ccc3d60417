"""``formation-mj check NAME``: the registry's invariants on one registered paper, built-in or
external, each failure one line naming the file (or module) and what to change.

What it checks, for every scenario file of the paper:

- the law imports with mujoco, dm_control and pydantic blocked (laws are NumPy);
- every key of the file round-trips through ``--set`` (written as a user writes it, it gives the
  same scenario);
- every claim can fail and can pass: a constant signal just past its bound fails it, one just
  inside passes it (the bound less its allowance on each plant);
- each scenario runs end to end at reduced length (two control periods) on each of its plants,
  returning exactly the series, metrics and constants its paper declares, and its report section
  and figures render (PNGs);
- it declares a ``[domain]`` whose shipped point is inside, each variable of which can be set
  (every element at the middle of its range validates), and whose paper's hypothesis check can
  be called (a list of reasons back).
"""

import importlib
import json
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from formation_mj import catalog, spec
from formation_mj.errors import FormationError
from formation_mj.registry import PAPERS

BLOCKED = """
import importlib, importlib.abc, sys
class Blocked(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] in {"mujoco", "dm_control", "pydantic"}:
            raise ImportError(f"{name} is blocked")
sys.meta_path.insert(0, Blocked())
for name in sys.argv[1:]:
    importlib.import_module(name)
"""


def scenario_files(name: str) -> list[Path]:
    """The scenario files (built-in and external) whose ``[law]`` kind is ``name``."""
    files = [catalog.scenario_dir() / f"{n}.toml" for n in catalog.builtin_names()]
    files += [path for path, _ in catalog.external_scenarios().values()]
    return [p for p in files if _kind_of(p) == name]


def _kind_of(path: Path) -> str | None:
    """A scenario file's ``[law]`` kind; None for a file that does not read (``check`` of its
    paper then loads it and says why)."""
    try:
        return catalog.read_tables(path).get("law", {}).get("kind")
    except FormationError:
        return None


def law_imports_bare(package: str) -> list[str]:
    """The law module under the block (one line where it needs a blocked package), imported in a
    fresh interpreter on this process's path."""
    path = os.pathsep.join(p for p in sys.path if p)
    done = subprocess.run(
        [sys.executable, "-c", BLOCKED, f"{package}.law"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": path},
    )
    if done.returncode == 0:
        return []
    last = (done.stderr.strip().splitlines() or ["?"])[-1]
    return [f"{package}.law: must import without mujoco, dm_control and pydantic ({last})"]


def leaves(node, key=""):
    """(dotted key, value) of every scalar or array of scalars of a scenario table."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, f"{key}.{k}" if key else k)
    elif isinstance(node, list) and any(isinstance(v, dict | list) for v in node):
        for i, v in enumerate(node):
            yield from leaves(v, f"{key}.{i}")
    else:
        yield key, node


def toml_value(value) -> str:
    """A value as a user writes it after ``--set``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(value)


def round_trips(path: Path) -> list[str]:
    """Every key set to its own value gives the same scenario."""
    raw = catalog.read_tables(path)
    overrides = [f"{k}={toml_value(v)}" for k, v in leaves(raw) if k != "law.kind"]
    try:
        same = spec.load(str(path), overrides).model_dump() == spec.load(str(path)).model_dump()
    except FormationError as exc:
        return [f"{path}: a key does not round-trip through --set: {exc}"]
    return [] if same else [f"{path}: setting its keys to their own values changes the scenario"]


def claims_can_fail_and_pass(s, allowances: dict[str, float]) -> list[str]:
    """Constant signals just past and just inside each claim's bound (less its allowance)."""
    from formation_mj.claims import evaluate

    out = []
    for claim in s.claims:
        bound = claim.bound - allowances.get(claim.allowance, 0.0)
        if not np.isfinite(bound):
            out.append(f"{s.source}: claim {claim.id}: its bound is not finite")
            continue
        t = np.linspace(0.0, claim.after + 1.0, 50)
        above = claim.check in ("min_at_least", "min_above", "above_after")
        step = 1e-3 * max(1.0, abs(bound))
        past, inside = (bound - step, bound + step) if above else (bound + step, bound - step)
        for value, expected in ((past, False), (inside, True)):
            series = {claim.signal: np.full(t.shape, value)}
            if (
                evaluate(claim, t, series, {claim.signal: value, **allowances}).passed
                is not expected
            ):
                what = "fail" if expected is False else "pass"
                out.append(f"{s.source}: claim {claim.id} cannot {what}: check its check and bound")
    return out


def short_run(s, plant: str):
    """The scenario judged after two control periods on ``plant`` (a metric's fit over so few
    samples may warn: what is checked is its name, not its value)."""
    from formation_mj.evaluate import judge
    from formation_mj.runner import run

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return judge(run(s, plant, duration=2 * s.run.period(plant)))


def declared(outcome) -> list[str]:
    """The run's series, metrics and constants are the paper's declared ones."""
    from formation_mj.evaluate import names

    r = outcome.result
    paper, where = PAPERS[r.spec.law.kind], f"{r.spec.source} on {r.plant}"
    series, metrics = names(r.spec)  # the paper's, and a task's where the scenario has one
    out = []
    if set(outcome.series) != series:
        out.append(f"{where}: signals gives {sorted(outcome.series)}, declares "
                   f"{sorted(series)} (@produces)")  # fmt: skip
    if set(outcome.metrics) != metrics:
        extra = set(outcome.metrics) ^ metrics
        out.append(f"{where}: metrics and their @produces differ in {sorted(extra)}")
    if set(r.constants) != set(paper.constants):
        out.append(f"{where}: the law's constants {sorted(r.constants)} are not the kind's "
                   f"{sorted(paper.constants)}")  # fmt: skip
    points = r.recording.columns.get(paper.points)
    if points is None or points.shape[1:] != (r.spec.robots.n, 2):
        out.append(f"{where}: the kind's points column {paper.points!r} is not (K, N, 2)")
    return out


def renders(outcomes: list, folder: Path) -> list[str]:
    """The report section and every figure of the paper's FIGURES, as PNGs."""
    from formation_mj import report

    s = outcomes[0].result.spec
    paper = PAPERS[s.law.kind]
    try:
        report.write([outcomes], folder, "check")
    except Exception as exc:  # a figure or a table of the paper's own that breaks
        return [f"{s.source}: its report or figures fail ({type(exc).__name__}: {exc})"]
    out = []
    figures = importlib.import_module(paper.figures).FIGURES if paper.figures else {}
    for png in figures:
        path = folder / f"{s.name}-{png}.png"
        if not path.is_file() or path.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
            out.append(f"{s.source}: figure {png!r} ({paper.figures}) drew no PNG")
    return out


def domain_holds(s) -> list[str]:
    """A scenario's ``[domain]``: declared, its keys resolve, its shipped point inside, each
    variable settable at the middle of its range, its paper's hypothesis check callable."""
    from formation_mj import domain

    where = f"{s.source}: domain"
    if s.domain is None:
        return [f"{where}: none declared: the promise is stated over nothing (add a [domain])"]
    try:
        space = domain.Space(s)
    except FormationError as exc:
        return [f"{where}: {exc}"]
    out = []
    team = domain.plants.team(PAPERS[s.law.kind].team)
    try:  # the paper's check (and the generic ones) on the shipped start
        why = domain.hypotheses(s, team, s.run.seed)
        if not (isinstance(why, list) and all(isinstance(w, str) for w in why)):
            out.append(f"{where}: its paper's hypotheses() returns no list of str")
    except Exception as exc:
        out.append(f"{where}: its paper's hypotheses() raises {type(exc).__name__}: {exc}")
    ids = [c.id for c in s.claims]
    for k, claim in enumerate(s.domain.claims):
        if claim not in ids:
            out.append(f"{where}.claims.{k}: no claim {claim!r} in this file")
    if why := space.violations(space.shipped):
        out.append(f"{where}: the shipped point is outside it: {why[0]}")
    for k, v in enumerate(s.domain.variables):
        unit = space.unit(space.shipped)
        mine = np.array([e.variable == k for e in space.elements])
        values = space.values(np.where(mine, 0.5, unit))
        try:
            space.load(values)
        except FormationError as exc:
            out.append(f"{where}.variables.{k} ({v.name}): its middle cannot be set: {exc}")
    return out


def check(name: str) -> list[str]:
    """Every failure of paper ``name``'s invariants, one line each (empty: it keeps them all).

    Raises:
        FormationError: no paper of that name is registered, or it has no scenario file.
    """
    if name not in PAPERS:
        raise FormationError(f"check: no paper {name!r} is registered (known: {', '.join(PAPERS)})")
    PAPERS[name]  # imported now: a plugin that does not import is its one line (PluginError)
    files = scenario_files(name)
    if not files:
        raise FormationError(f"check: paper {name!r} has no scenario file")
    out = law_imports_bare(PAPERS.package(name))
    for path in files:
        out += round_trips(path)
        s = spec.load(str(path))
        out += domain_holds(s)
        outcomes = []
        for plant in s.plants:
            try:
                outcome = short_run(s, plant)
            except FormationError as exc:
                out.append(f"{path}: does not run on {plant}: {exc}")
                continue
            outcomes.append(outcome)
            out += declared(outcome)
            allowances = {c.allowance: outcome.metrics.get(c.allowance, np.nan)
                          for c in s.claims if c.allowance}  # fmt: skip
            if plant == s.plants[0] or allowances:
                out += claims_can_fail_and_pass(s, allowances)
        if outcomes:
            with tempfile.TemporaryDirectory() as folder:
                out += renders(outcomes, Path(folder))
    return out
