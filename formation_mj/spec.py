"""Scenario files: TOML, overridden by ``--set``, validated into a frozen ScenarioSpec.

The ``[law]`` table is validated by the model of the paper its ``kind`` names (the registry).
Every error names the file and the dotted key, so the CLI can print one line and exit 2.
"""

import tomllib
from typing import Any

from pydantic import ValidationError

from formation_mj.catalog import builtin_names, read_tables, resolve
from formation_mj.errors import ConfigError, ScenarioError
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec

__all__ = [
    "ScenarioSpec", "builtin_names", "load", "parse_override", "read_tables", "resolve", "to_dict",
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
    path = resolve(name_or_path)
    source = str(path)
    raw = read_tables(path, ())
    overridden: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        _apply(raw, key, value, f"{source} (--set {text})")
        overridden[key] = text
    config = _paper_of(raw, source, overridden)
    context = {"config": config, "task": PAPERS.task(raw["law"]["kind"])}
    try:
        spec = ScenarioSpec.model_validate(raw, context=context)
    except ValidationError as exc:
        raise _scenario_error(exc, source, overridden) from None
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
    return spec.model_copy(update={"source": source})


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
