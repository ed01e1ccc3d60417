"""The example law's ``[law]`` table: validated before any run, one line naming the file and the
key for a bad value; and ``TASK``, the law's mapping of a shared task into that table."""

from typing import Literal

from formation_mj.errors import ConfigError
from formation_mj.schema import (
    Count,
    LawConfig,
    Positive,
    Robots,
    Task,
    TaskPath,
    Vec2,
    WeightedEdge,
    check_edges,
)


class Config(LawConfig):
    """gain: k [1/s]; offsets: c_i [m], one per robot; edges: a_ij of the graph; pins: the robots
    that hear the leader (b_i = 1), none for plain consensus; leader: its path (with pins)."""

    kind: Literal["consensus"]
    gain: Positive
    offsets: tuple[Vec2, ...]
    edges: tuple[WeightedEdge, ...]
    pins: tuple[Count, ...] = ()
    leader: TaskPath | None = None

    def check(self, robots, run) -> None:
        if len(self.offsets) != robots.n:
            raise ConfigError("law.offsets", f"{len(self.offsets)} offsets for N = {robots.n}")
        check_edges(self.edges, robots.n)
        if bool(self.pins) != (self.leader is not None):
            raise ConfigError("law.pins", "pins and a leader go together: give both or neither")
        if self.leader is not None:
            self.leader.check("law.leader")
        for k, p in enumerate(self.pins):
            if p > robots.n:
                raise ConfigError(f"law.pins.{k}", f"robot {p} does not exist (N = {robots.n})")


def task(task: Task, law: dict, robots: Robots) -> dict:
    """The task's places, graph, pins and leader as this law's table; the file gives the gain."""
    return task.fill(law, {"offsets": [list(c) for c in task.formation],
                           "edges": task.edge_tables(), "pins": list(task.pins),
                           "leader": task.leader.model_dump()})  # fmt: skip


CONFIG = Config
TASK = task
