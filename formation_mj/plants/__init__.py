"""Plants by robot kind: ``mobile`` (wheeled robots and pucks), ``arms`` and ``track`` (sonar robots
on a taped circle), each the only code that
touches its MuJoCo data, each with the paper's ideal model beside it as the oracle.

A team module offers ``initial_state(robots, rngs)`` and ``build(robots, plant, period, period_key,
state, command, rngs)``; a paper names its team, and the runner imports that module only.
"""

import importlib
from types import ModuleType

TEAMS = ("mobile", "arms", "track")


def team(name: str) -> ModuleType:
    """The plant module of a team kind (imported on first use: arms need Pinocchio)."""
    if name not in TEAMS:
        raise ValueError(f"unknown team kind {name!r} (known: {', '.join(TEAMS)})")
    return importlib.import_module(f"formation_mj.plants.{name}")
