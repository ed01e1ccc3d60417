"""Scenario files: TOML, overridden by ``--set``, validated into a frozen ScenarioSpec.

The ``[law]`` table is validated by the model of the paper its ``kind`` names (the registry).
Every error names the file and the dotted key, so the CLI can print one line and exit 2.
"""

import math
import tomllib
from typing import Any

from pydantic import ValidationError

from formation_mj.catalog import builtin_names, read_tables, resolve
from formation_mj.errors import ConfigError, ScenarioError
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec

# A team is placed one way: setting one placement of [robots] sets the other aside (a domain's
# point, or --set robots.initial_poses=[...], places a team its file places at random).
PLACEMENTS = {"robots.initial_poses": "random", "robots.random": "initial_poses"}

__all__ = [
    "ScenarioSpec", "builtin_names", "check_keys", "expand", "inline", "load", "parse_override",
    "raw", "read_tables", "resolve", "tables", "to_dict",
]  # fmt: skip


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (dotted key, value); VALUE is read as a TOML value, else as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", text, "expected KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def _apply(raw: dict, key: str, value: Any, source: str) -> None:
    node: Any = raw
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and isinstance(node.get(part), dict | list):
            node = node[part]
        elif isinstance(node, dict) and part not in node:
            node = node.setdefault(part, {})  # unknown sections are rejected by validation
        else:
            raise ScenarioError(source, ".".join(parts[: depth + 1]), "is not a table")
    last = parts[-1]
    if isinstance(node, list):
        if not (last.isdigit() and int(last) < len(node)):
            raise ScenarioError(source, key, "index out of range")
        node[int(last)] = value
    else:
        node[last] = value
        if key in PLACEMENTS:
            node.pop(PLACEMENTS[key], None)


def raw(name_or_path: str, overrides: tuple[str, ...] | list[str] = ()) -> dict:
    """A scenario's tables as read (``extends`` merged) with the overrides applied, unvalidated:
    what a file that states the scenario whole holds (``falsify``'s counterexample)."""
    return _read(name_or_path, overrides)[1]


def _read(name_or_path: str, overrides) -> tuple[str, dict, dict[str, str]]:
    """(source, the tables with the overrides applied, key -> the override that set it)."""
    path = resolve(name_or_path)
    source = str(path)
    tables = read_tables(path, ())
    overridden: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        _apply(tables, key, value, f"{source} (--set {text})")
        overridden[key] = text
    return source, tables, overridden


def _paper_of(raw: dict, source: str, overridden: dict[str, str]):
    """The ``[law]`` model of the registered paper that ``law.kind`` names."""
    law = raw.get("law")
    if not isinstance(law, dict):
        raise _named(ScenarioError(source, "law", "required table is missing"), overridden)
    kind = law.get("kind")
    if kind not in PAPERS:
        known = ", ".join(sorted(PAPERS))
        error = ScenarioError(source, "law.kind", f"unknown law kind {kind!r} (known: {known})")
        raise _named(error, overridden)
    return PAPERS.config(kind)


def load(
    name_or_path: str, overrides: tuple[str, ...] | list[str] = (), study: bool = True
) -> ScenarioSpec:
    """Read, override and validate a scenario.

    Args:
        name_or_path: a built-in scenario name or a ``.toml`` path.
        overrides: ``KEY=VALUE`` strings applied before validation.
        study: also validate every point of its ``[degradation]`` study (a point's own load
            does not, or it would recurse).

    Raises:
        ScenarioError: naming the file (and ``--set`` when an override is at fault) and the key.
    """
    source, raw, overridden = _read(name_or_path, overrides)
    config = _paper_of(raw, source, overridden)
    context = {"config": config, "task": PAPERS.task(raw["law"]["kind"])}
    try:
        spec = ScenarioSpec.model_validate(raw, context=context)
    except ValidationError as exc:
        raise _scenario_error(exc, source, overridden) from None
    spec = spec.model_copy(update={"source": source})
    if spec.domain is not None:
        try:
            check_keys(spec)
        except ScenarioError as exc:
            raise _named(exc, overridden) from None
    if study and spec.degradation is not None:
        d = spec.degradation
        for value in d.values:  # a key or value the scenario refuses is the table's fault
            try:
                load(name_or_path, (*overrides, f"{d.key}={value}"), study=False)
            except ScenarioError as exc:
                # the key's fault where it names nothing there; else the value's
                no_such = exc.message in ("unknown key", "is not a table", "index out of range")
                table = "degradation.key" if no_such else "degradation.values"
                error = ScenarioError(source, table, f"{d.key} = {value}: {exc.key}: {exc.message}")
                raise _named(error, overridden) from None
    return spec


def _scenario_error(exc: ValidationError, source: str, overridden: dict[str, str]) -> ScenarioError:
    err = exc.errors()[0]
    ctx_err = err.get("ctx", {}).get("error")
    if isinstance(ctx_err, ConfigError):
        key, message = ctx_err.key, ctx_err.message
    else:
        key = ".".join(str(p) for p in err["loc"]) or "(top level)"
        message = {"extra_forbidden": "unknown key", "missing": "required key is missing"}.get(
            err["type"], err["msg"]
        )
    return _named(ScenarioError(source, key, message), overridden)


def _named(error: ScenarioError, overridden: dict[str, str]) -> ScenarioError:
    """The error with the overrides that may have caused it named beside the file."""
    key = error.key
    related = [
        t
        for k, t in overridden.items()
        if key == k or key.startswith(k + ".") or k.startswith(key + ".")
    ]
    # an override can break a check on another key (a leader beyond N): then name them all
    named = related or list(overridden.values())
    if not named:
        return error
    source = f"{error.source} (" + ", ".join(f"--set {t}" for t in named) + ")"
    return ScenarioError(source, key, error.message)


def to_dict(spec: ScenarioSpec) -> dict:
    """JSON-ready dict of a spec (as it ran, overrides applied)."""
    return spec.model_dump(mode="json", by_alias=True)


def expand(tree: dict, key: str) -> list[tuple[tuple, int]]:
    """The concrete paths a domain key names in a scenario's tables, each with the length of its
    prefix up to the first ``*`` (the whole path where it has none).

    Raises:
        ConfigError: the key names nothing there, or a table rather than a number.
    """
    parts = key.split(".")
    found: list[tuple[tuple, int]] = []

    def walk(node, depth: int, path: tuple, prefix: int | None) -> None:
        if depth == len(parts):
            if isinstance(node, bool) or not isinstance(node, int | float):
                raise ConfigError(".".join(map(str, path)), "is not a number")
            found.append((path, len(path) if prefix is None else prefix))
            return
        part = parts[depth]
        if part == "*":
            if not isinstance(node, list) or not node:
                raise ConfigError(".".join(map(str, path)), "is not a list to span with *")
            for i, child in enumerate(node):
                walk(child, depth + 1, (*path, i), len(path) if prefix is None else prefix)
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            walk(node[int(part)], depth + 1, (*path, int(part)), prefix)
        elif isinstance(node, dict) and node.get(part) is not None:
            walk(node[part], depth + 1, (*path, part), prefix)
        else:
            raise ConfigError(".".join(map(str, (*path, part))), "names nothing in the scenario")

    walk(tree, 0, (), None)
    return found


def tables(spec: ScenarioSpec, rows=None) -> dict:
    """The scenario's tables as ``--set`` names them; a team placed at random gets the rows it
    draws as ``robots.initial_poses`` (``rows``; placeholders where None, for the keys alone)."""
    tree = to_dict(spec)
    robots = tree["robots"]
    if robots.get("initial_poses") is None and robots.get("random") is not None:
        n = robots["random"]["count"]
        robots["initial_poses"] = (
            [[0.0, 0.0, 0.0]] * n if rows is None else [list(map(float, r)) for r in rows]
        )
    return tree


def check_keys(spec: ScenarioSpec) -> None:
    """Every domain key names numbers of the scenario.

    Raises:
        ScenarioError: naming ``domain.variables.K.key``.
    """
    tree = tables(spec)
    for k, v in enumerate(spec.domain.variables):
        try:
            expand(tree, v.key)
        except ConfigError as exc:
            raise ScenarioError(
                spec.source, f"domain.variables.{k}.key", f"{v.key}: {exc.key} {exc.message}"
            ) from None


def inline(value) -> str:
    """A value as ``--set`` reads it (TOML): exact floats (repr), nested lists."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(inline(v) for v in value) + "]"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"not a number: {value!r}")
    if isinstance(value, int):
        return str(value)
    return repr(float(value)) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
