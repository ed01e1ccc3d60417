"""PAPERS: the one registry of papers, by the ``kind`` their scenario files name.

A new paper is a new folder ``formation_mj/papers/<paper>/`` and one line below, or a package of
its own, installed separately, that names itself in the entry-point group ``formation_mj.papers``
(``name = "package"``): the same folder in the user's own package, its scenario files in its own
``scenarios/`` folder (:func:`Registry.discover`). The folder's
``config.py`` names its ``[law]`` model ``CONFIG`` (and, for a law that runs on shared tasks, its
mapping of a task into its ``[law]`` table, ``TASK``) and its ``kind.py`` its PaperKind ``KIND``; each
is imported on first use, so reading a scenario imports its paper's config alone, and running it
imports that one paper. A law that draws from the seed says which streams, from its ``[law]``
table, in the package's own ``__init__.py`` (``seed_draws(table)``): ``list`` reads it there,
without NumPy or pydantic.
"""

import importlib
import importlib.metadata
import importlib.resources
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from formation_mj.errors import FormationError

if TYPE_CHECKING:  # importing the registry imports no paper and nothing numeric
    from formation_mj.kinds import PaperKind
    from formation_mj.schema import LawConfig

GROUP = "formation_mj.papers"  # the entry points of papers outside this package


class PluginError(FormationError):
    """An external paper that cannot be used: its package, and why."""


class Registry(Mapping[str, "PaperKind"]):
    """Papers by name, each given as the package that holds it or as a PaperKind already built;
    a name given twice is an error."""

    def __init__(self, *kinds: "PaperKind", **packages: str) -> None:
        self._packages: dict[str, str] = {}
        self._kinds: dict[str, PaperKind] = {}
        self.external: dict[str, str] = {}  # paper name -> package, of the entry points' papers
        self.problems: dict[str, str] = {}  # package -> why its paper is not registered
        for name, package in packages.items():
            self._claim(name)
            self._packages[name] = package
        for kind in kinds:
            self.register(kind)

    def discover(self, group: str = GROUP) -> None:
        """Register the papers that installed packages name in the entry-point ``group``
        (``name = "package"``), each at most once; a name that clashes with a registered paper or
        another package's is a problem of that package (``problems``), never an error here, so
        that the other papers are unaffected."""
        claims: dict[str, list[str]] = {}
        for ep in importlib.metadata.entry_points(group=group):
            claims.setdefault(ep.name, []).append(ep.value)
        for name, packages in claims.items():
            if self.external.get(name) in packages:
                continue  # found before
            if name in self:
                owner = self.external.get(name, "formation_mj")
                for package in packages:
                    self.problems[package] = f"its paper {name!r} is {owner}'s already"
                continue
            if len(packages) > 1:
                for package in packages:
                    others = ", ".join(p for p in packages if p != package)
                    self.problems[package] = f"its paper {name!r} is also claimed by {others}"
                continue
            self._packages[name] = self.external[name] = packages[0]

    def package(self, name: str) -> str:
        """The package that holds paper ``name`` (its ``config``, ``law``, ``kind``)."""
        if name in self._packages:
            return self._packages[name]
        return self._kinds[name].build.__module__.rpartition(".")[0]

    def scenario_folders(self) -> dict[str, Path]:
        """Each external paper's package -> its ``scenarios/`` folder (where it has one); a
        package that does not import is a problem, not an error."""
        out = {}
        for package in self.external.values():
            try:
                folder = Path(str(importlib.resources.files(package) / "scenarios"))
            except Exception as exc:  # a plugin's own import error: it breaks only itself
                self.problems[package] = f"does not import ({type(exc).__name__}: {exc})"
                continue
            if folder.is_dir():
                out[package] = folder
        return out

    def _import(self, name: str, module: str):
        """``{package}.{module}`` of paper ``name``; an external package that fails names itself.

        Raises:
            PluginError: an external paper's module does not import.
        """
        package = self._packages[name]
        try:
            return importlib.import_module(f"{package}.{module}")
        except Exception as exc:
            if name not in self.external:
                raise
            raise PluginError(
                f"external paper {name!r} (package {package}): {package}.{module} does not "
                f"import ({type(exc).__name__}: {exc})"
            ) from None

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
        config = getattr(self._import(name, "config"), "CONFIG", None)
        if config is None and name in self.external:
            raise PluginError(
                f"external paper {name!r} (package {self._packages[name]}): its config.py "
                "names no CONFIG"
            )
        return config

    def task(self, name: str):
        """Paper ``name``'s mapping of a shared task into its own ``[law]`` table, ``(task, law
        table, robots) -> law table`` (its config module's ``TASK``), or None: a law that runs on
        no task. A paper registered built has none."""
        if name in self._kinds and name not in self._packages:
            return None
        return getattr(self._import(name, "config"), "TASK", None)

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
            kind = getattr(self._import(name, "kind"), "KIND", None)
            if name in self.external:
                from formation_mj.kinds import PaperKind

                if not isinstance(kind, PaperKind) or kind.name != name:
                    raise PluginError(
                        f"external paper {name!r} (package {self._packages[name]}): its kind.py "
                        f"builds no PaperKind named {name!r} as KIND"
                    )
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
    consensus="formation_mj.papers.consensus",
)
PAPERS.discover()
EXAMPLE = "consensus"  # the built-in example law, which ``formation-mj new`` copies and renames
