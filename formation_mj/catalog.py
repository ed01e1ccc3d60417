"""The built-in scenarios at a glance, read from their TOML alone: what ``list`` prints.

No validation and no numerics, so ``list`` starts at once (``spec.load`` validates; the tests check
this view against it for every built-in scenario). Also the names of the seed streams.
"""

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from formation_mj.registry import PAPERS
from formation_mj.resources import data_dir

PLANTS = ("ideal", "mujoco")  # a scenario's plants when its file names none

# The named streams a run's root seed spawns, in spawn order (runner.seed_streams).
SEED_STREAMS = ("initial_poses", "sensors", "network", "disturbances")


def scenario_dir() -> Path:
    """The built-in scenarios folder."""
    return data_dir("scenarios")


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.toml"))


def in_order(drawn: set[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Seed stream names in SEED_STREAMS order."""
    return tuple(name for name in SEED_STREAMS if name in drawn)


def team_draws(robots: Mapping[str, Any]) -> tuple[str, ...]:
    """The seed streams a ``[robots]`` table draws from: random or jittered initial poses, bounded
    joint disturbances, and a track team's phases and sonar noise."""
    track = robots.get("track") is not None
    poses = track or robots.get("random") is not None or (robots.get("jitter") or 0) > 0
    return (
        ("initial_poses",) * poses
        + ("sensors",) * track
        + ("disturbances",) * bool(robots.get("disturbance_bound"))
    )


@dataclass(frozen=True)
class Entry:
    """One built-in scenario as its file states it."""

    name: str
    seed: str
    section: str
    plants: tuple[str, ...]
    tags: tuple[str, ...]
    seed_draws: tuple[str, ...]


def entries() -> list[Entry]:
    """Every built-in scenario, by name."""
    out = []
    for name in builtin_names():
        raw = tomllib.loads((scenario_dir() / f"{name}.toml").read_text(encoding="utf-8"))
        paper, law = raw.get("paper", {}), raw.get("law", {})
        draws = {*team_draws(raw.get("robots", {})), *PAPERS.seed_draws(law.get("kind"), law)}
        out.append(
            Entry(
                name=raw.get("name", name),
                seed=str(paper.get("seed", "?")),
                section=paper.get("section", ""),
                plants=tuple(raw.get("plants", PLANTS)),
                tags=tuple(raw.get("tags", ())),
                seed_draws=in_order(draws),
            )
        )
    return out
