"""PAPERS: the one registry of papers, by the ``kind`` their scenario files name.

A new paper is a new folder ``formation_mj/papers/<paper>/`` and one line below.
"""

from collections.abc import Iterator, Mapping

from formation_mj.kinds import PaperKind
from formation_mj.papers.circle.kind import CIRCLE
from formation_mj.papers.taskspace.kind import TASKSPACE
from formation_mj.papers.tvf.kind import TVF


class Registry(Mapping[str, PaperKind]):
    """Papers by name; registering a name twice is an error."""

    def __init__(self, *kinds: PaperKind) -> None:
        self._kinds: dict[str, PaperKind] = {}
        for kind in kinds:
            self.register(kind)

    def register(self, kind: PaperKind) -> PaperKind:
        """Add a paper.

        Raises:
            ValueError: a paper of that name is registered already.
        """
        if kind.name in self._kinds:
            raise ValueError(f"a paper named {kind.name!r} is registered already")
        self._kinds[kind.name] = kind
        return kind

    def __getitem__(self, name: str) -> PaperKind:
        return self._kinds[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._kinds)

    def __len__(self) -> int:
        return len(self._kinds)


PAPERS = Registry(CIRCLE, TVF, TASKSPACE)
