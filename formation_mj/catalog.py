"""The scenarios at a glance (the built-in ones and the external papers'), read from their TOML
alone: what ``list`` prints.

No validation and no numerics, so ``list`` starts at once (``spec.load`` validates; the tests check
this view against it for every built-in scenario). Also the names of the seed streams.
"""

import copy
import functools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from formation_mj.errors import ScenarioError
from formation_mj.registry import PAPERS
from formation_mj.resources import data_dir

PLANTS = ("ideal", "mujoco")  # a scenario's plants when its file names none

# The named streams a run's root seed spawns, in spawn order (runner.seed_streams).
SEED_STREAMS = ("initial_poses", "sensors", "network", "disturbances", "faults")


def scenario_dir() -> Path:
    """The built-in scenarios folder."""
    return data_dir("scenarios")


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.toml"))


def external_scenarios() -> dict[str, tuple[Path, str]]:
    """The scenario files of the external papers' packages (their ``scenarios/`` folders): name
    -> (path, package), sorted; a built-in name wins over an external one."""
    builtin = set(builtin_names())
    found = {}
    for package, folder in PAPERS.scenario_folders().items():
        for path in sorted(folder.glob("*.toml")):
            if path.stem not in builtin and path.stem not in found:
                found[path.stem] = (path, package)
    return dict(sorted(found.items()))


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
    if candidate.is_file():
        return candidate
    external = external_scenarios()
    if name_or_path in external:
        return external[name_or_path][0]
    known = ", ".join([*builtin_names(), *external])
    raise ScenarioError(name_or_path, "", f"unknown scenario (known: {known})")


def read_tables(path: Path, seen: tuple[str, ...] = ()) -> dict:
    """A scenario file's tables; a file with ``extends = "NAME"`` is the scenario NAME (a
    built-in name or a path) with the file's own tables merged over it: tables key by key,
    any other value (arrays of tables such as ``[[claims]]`` too) replaced whole."""
    source = str(path)
    try:
        stat = path.stat()
        raw = _parsed(source, (stat.st_mtime_ns, stat.st_size, stat.st_ino))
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
    merged = read_tables(base_path, (*seen, str(path.resolve())))
    _merge(merged, raw)
    return merged


def _parsed(source: str, version: tuple[int, int, int]) -> dict:
    """A file's TOML, parsed once per version of the file (its mtime, size and inode: a
    falsifier loads its scenario at every point it checks): a copy, which the caller may change."""
    return copy.deepcopy(_parse(source, version))


@functools.lru_cache(maxsize=256)
def _parse(source: str, version: tuple[int, int, int]) -> dict:
    return tomllib.loads(Path(source).read_bytes().decode("utf-8"))


def _merge(into: dict, over: dict) -> None:
    """Merge ``over`` into ``into`` in place: tables key by key, other values replaced."""
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value


def in_order(drawn: set[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Seed stream names in SEED_STREAMS order."""
    return tuple(name for name in SEED_STREAMS if name in drawn)


def team_draws(robots: Mapping[str, Any]) -> tuple[str, ...]:
    """The seed streams a ``[robots]`` table draws from: random or jittered initial poses (or
    spread joint angles), bounded joint disturbances, and a track team's phases and sonar noise."""
    track = robots.get("track") is not None
    poses = track or robots.get("random") is not None or (robots.get("jitter") or 0) > 0
    poses = poses or (robots.get("initial_q_spread") or 0) > 0
    return (
        ("initial_poses",) * poses
        + ("sensors",) * track
        + ("disturbances",) * bool(robots.get("disturbance_bound"))
    )


def fault_draws(faults: Mapping[str, Any]) -> tuple[str, ...]:
    """The seed streams a ``[faults]`` table draws from: lost messages, noisy sensors."""
    noisy = any((f.get("noise") or 0) > 0 for f in faults.get("robots", ()))
    return ("network",) * bool(faults.get("loss")) + ("faults",) * noisy


def study_grid(degradation: Mapping[str, Any] | None) -> str:
    """A ``[degradation]`` table's axis as ``--grid`` takes it (``Degradation.grid``); "" if none."""
    if not isinstance(degradation, Mapping):
        return ""
    return f"{degradation.get('key', '?')}=" + ",".join(map(str, degradation.get("values", ())))


@dataclass(frozen=True)
class Entry:
    """One built-in scenario as its file states it."""

    name: str
    seed: str
    section: str
    plants: tuple[str, ...]
    tags: tuple[str, ...]
    seed_draws: tuple[str, ...]
    study: str = ""  # a degradation study's axis (``Degradation.grid``), "" for a plain scenario
    external: str = ""  # the package of an external paper's scenario, "" for a built-in


def entries(external: bool = False) -> list[Entry]:
    """Every built-in scenario, by name (``external``: then the external papers' scenarios)."""
    out = []
    files = [(scenario_dir() / f"{name}.toml", "") for name in builtin_names()]
    if external:
        files += list(external_scenarios().values())
    for path, package in files:
        try:
            out.append(_entry(path, package))
        except Exception as exc:
            if not package:  # a built-in file that does not read is the project's bug
                raise
            PAPERS.problems[package] = f"{path}: {exc}"  # an external one is its package's
    return out


def _entry(path: Path, package: str) -> Entry:
    """One scenario file as it states itself (``package``: the external one it comes from)."""
    raw = read_tables(path)
    paper, law = raw.get("paper", {}), raw.get("law", {})
    draws = {
        *team_draws(raw.get("robots", {})),
        *PAPERS.seed_draws(law.get("kind"), law),
        *fault_draws(raw.get("faults", {})),
    }
    return Entry(
        name=raw.get("name", path.stem),
        seed=str(paper.get("seed", "?")),
        section=paper.get("section", ""),
        plants=tuple(raw.get("plants", PLANTS)),
        tags=tuple(raw.get("tags", ())),
        seed_draws=in_order(draws),
        study=study_grid(raw.get("degradation")),
        external=package,
    )
