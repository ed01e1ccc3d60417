"""Scenario files: TOML, overridden by ``--set``, validated into a frozen ScenarioSpec.

The ``[law]`` table is validated by the model of the paper its ``kind`` names (the registry).
Every error names the file and the dotted key, so the CLI can print one line and exit 2.
"""

import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from formation_mj.catalog import builtin_names, scenario_dir
from formation_mj.errors import ConfigError, ScenarioError
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec

__all__ = ["ScenarioSpec", "builtin_names", "load", "parse_override", "resolve", "to_dict"]


def resolve(name_or_path: str) -> Path:
    """A built-in scenario name or a path to a TOML file -> the file's path."""
    try:
        return _resolve(name_or_path)
    except OSError as exc:  # a name too long, a folder we may not look into
        raise ScenarioError(name_or_path, "", f"cannot be read ({exc.strerror or exc})") from None


def _resolve(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml":
        if not p.is_file():
            raise ScenarioError(str(p), "", "no such file")
        return p
    candidate = scenario_dir() / f"{name_or_path}.toml"
    if not candidate.is_file():
        raise ScenarioError(
            name_or_path, "", f"unknown scenario (known: {', '.join(builtin_names())})"
        )
    return candidate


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


def _read(path: Path, seen: tuple[str, ...]) -> dict:
    """A scenario file's tables; a file with ``extends = "NAME"`` is the scenario NAME (a
    built-in name or a path) with the file's own tables merged over it: tables key by key,
    any other value (arrays of tables such as ``[[claims]]`` too) replaced whole."""
    source = str(path)
    try:
        raw = tomllib.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(source, "", f"is not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"not valid TOML ({exc})") from None
    if "extends" not in raw:
        return raw
    base = raw.pop("extends")
    if not isinstance(base, str):
        raise ScenarioError(source, "extends", "must be a scenario name or a .toml path")
    if "name" not in raw:
        raise ScenarioError(source, "name", f"required: a file that extends {base!r} names itself")
    try:
        base_path = resolve(base)
    except ScenarioError as exc:
        raise ScenarioError(source, "extends", exc.message) from None
    if str(base_path.resolve()) in (*seen, str(path.resolve())):
        raise ScenarioError(source, "extends", f"{base!r} extends this file again (a cycle)")
    merged = _read(base_path, (*seen, str(path.resolve())))
    _merge(merged, raw)
    return merged


def _merge(into: dict, over: dict) -> None:
    """Merge ``over`` into ``into`` in place: tables key by key, other values replaced."""
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value


def load(name_or_path: str, overrides: tuple[str, ...] | list[str] = ()) -> ScenarioSpec:
    """Read, override and validate a scenario.

    Args:
        name_or_path: a built-in scenario name or a ``.toml`` path.
        overrides: ``KEY=VALUE`` strings applied before validation.

    Raises:
        ScenarioError: naming the file (and ``--set`` when an override is at fault) and the key.
    """
    path = resolve(name_or_path)
    source = str(path)
    raw = _read(path, ())
    overridden: dict[str, str] = {}
    for text in overrides:
        key, value = parse_override(text)
        _apply(raw, key, value, f"{source} (--set {text})")
        overridden[key] = text
    config = _paper_of(raw, source, overridden)
    try:
        spec = ScenarioSpec.model_validate(raw, context={"config": config})
    except ValidationError as exc:
        raise _scenario_error(exc, source, overridden) from None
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
