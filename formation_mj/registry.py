"""PAPERS: the one registry of papers, by the ``kind`` their scenario files name.

A new paper is a new folder ``formation_mj/papers/<paper>/`` and one line below. The folder's
``config.py`` names its ``[law]`` model ``CONFIG`` and its ``kind.py`` its PaperKind ``KIND``; each
is imported on first use, so reading a scenario imports its paper's config alone, and running it
imports that one paper. A law that draws from the seed says which streams, from its ``[law]``
table, in the package's own ``__init__.py`` (``seed_draws(table)``): ``list`` reads it there,
without NumPy or pydantic.
"""

import importlib
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # importing the registry imports no paper and nothing numeric
    from formation_mj.kinds import PaperKind
    from formation_mj.schema import LawConfig


class Registry(Mapping[str, "PaperKind"]):
    """Papers by name, each given as the package that holds it or as a PaperKind already built;
    a name given twice is an error."""

    def __init__(self, *kinds: "PaperKind", **packages: str) -> None:
        self._packages: dict[str, str] = {}
        self._kinds: dict[str, PaperKind] = {}
        for name, package in packages.items():
            self._claim(name)
            self._packages[name] = package
        for kind in kinds:
            self.register(kind)

    def _claim(self, name: str) -> None:
        if name in self:
            raise ValueError(f"a paper named {name!r} is registered already")

    def register(self, kind: "PaperKind") -> "PaperKind":
        """Add a paper already built.

        Raises:
            ValueError: a paper of that name is registered already.
        """
        self._claim(kind.name)
        self._kinds[kind.name] = kind
        return kind

    def config(self, name: str) -> "type[LawConfig]":
        """The ``[law]`` model of paper ``name``, without importing the rest of the paper."""
        if name in self._kinds:
            return self._kinds[name].config
        return importlib.import_module(f"{self._packages[name]}.config").CONFIG

    def seed_draws(self, name: str, law: Mapping[str, Any]) -> tuple[str, ...]:
        """The seed streams paper ``name``'s law draws from, given its ``[law]`` table: its
        package's ``seed_draws(table)``, where it has one; none otherwise (or for a paper
        registered built, or one not registered)."""
        package = self._packages.get(name)
        draws = getattr(importlib.import_module(package), "seed_draws", None) if package else None
        return tuple(draws(law)) if draws else ()

    def __getitem__(self, name: str) -> "PaperKind":
        kind = self._kinds.get(name)
        if kind is None:
            kind = importlib.import_module(f"{self._packages[name]}.kind").KIND
            self._kinds[name] = kind
        return kind

    def __contains__(self, name: object) -> bool:
        return name in self._kinds or name in self._packages

    def __iter__(self) -> Iterator[str]:
        return iter({**self._packages, **self._kinds})

    def __len__(self) -> int:
        return len({**self._packages, **self._kinds})


PAPERS = Registry(
    circle="formation_mj.papers.circle",
    tvf="formation_mj.papers.tvf",
    taskspace="formation_mj.papers.taskspace",
    pausego="formation_mj.papers.pausego",
    observer="formation_mj.papers.observer",
)
