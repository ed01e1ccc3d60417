"""Seed 001's ``[law]`` table: laws (23)-(24) with the repulsive fields (21)-(22)."""

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, Strict

from formation_mj.errors import ConfigError
from formation_mj.geometry import min_front_point_gap
from formation_mj.graph import FormationGraph, static_formation
from formation_mj.schema import (
    MAX_ROBOTS,
    Count,
    Frozen,
    LawConfig,
    NonNegative,
    Positive,
    Robots,
    Run,
    Task,
    TaskPath,
    Vec2,
    check_edges,
)


class Edge(Frozen):
    """Edge (R_j, R_i) of a formation graph: robot ``to`` receives from robot ``from``.

    Attributes:
        source: j, 1-based.
        to: i, 1-based.
        c: c_ji = R_i - R_j, desired position of i relative to j in the static formation [m].
    """

    source: Annotated[int, Strict(), Field(ge=1, le=MAX_ROBOTS, alias="from")]
    to: Count
    c: Vec2


class TvfConfig(LawConfig):
    """Seed 001, laws (23)-(24): time-varying formation tracking with repulsive fields (21)-(22).

    Attributes:
        front_point: l, distance of alpha_i ahead of the wheel axle, eq. (2) [m].
        k_m: leader tracking gain, eq. (23) [m/s per tanh unit].
        k_f: followers' formation gain, eq. (24).
        d: minimum allowed distance between front points, eq. (20) [m].
        epsilon_factor: epsilon = epsilon_factor * (2 eta_hat / d); the paper uses 4.
        leader: index n of the leader robot, 1-based.
        edges: formation graph with labels c_ji.
        quadrifolium_amplitude: a in m(t) = a sin(2 w t) [cos w t, sin w t] (a lobe's length) [m].
        quadrifolium_period: 2 pi / w [s].
        leader_path: instead of the quadrifolium keys, m(t) as a shared task's path moved by
            ``leader_offset`` (the leader robot's place about the task's leader).
        leader_offset: [m], with ``leader_path``.
        formation_frame: ``leader`` (C_ji = mu R(theta_n) c_ji, eq. (7): the formation turns with
            the leader robot) or ``world`` (C_ji = mu c_ji: R(theta_n) replaced by I, beyond the
            paper, for a task whose formation is fixed in the world; eq. (9) then has no w_n term).
        mu_amplitude: mu(t) = 1 + mu_amplitude sin(w t).
    """

    kind: Literal["tvf"]
    front_point: Positive
    k_m: Positive
    k_f: Positive
    d: Positive
    epsilon_factor: NonNegative
    leader: Count
    edges: tuple[Edge, ...] = Field(min_length=1)
    quadrifolium_amplitude: Positive | None = None
    quadrifolium_period: Positive | None = None
    leader_path: TaskPath | None = None
    leader_offset: Vec2 = (0.0, 0.0)
    formation_frame: Literal["leader", "world"] = "leader"
    mu_amplitude: Annotated[float, Strict(), Field(ge=0, lt=1, allow_inf_nan=False)]

    def reference(self):
        """m(t), the leader robot's reference (a ``leaders`` callable)."""
        from formation_mj.leaders import Quadrifolium, Shifted

        if self.leader_path is not None:
            return Shifted(self.leader_path.leader(), self.leader_offset)
        return Quadrifolium(self.quadrifolium_amplitude, 2 * np.pi / self.quadrifolium_period)

    def graph(self, n: int) -> FormationGraph:
        """The formation graph, 0-based."""
        return FormationGraph.from_edges(
            n, [(e.source - 1, e.to - 1) for e in self.edges], self.leader - 1
        )

    def check(self, robots: Robots, run: Run) -> None:
        """Consistency with the team: edges, spanning tree, labels, Remark 1, Assumption 2."""
        n = robots.n
        quadrifolium = (self.quadrifolium_amplitude, self.quadrifolium_period)
        if self.leader_path is None:
            for key, value in zip(("amplitude", "period"), quadrifolium, strict=True):
                if value is None:
                    raise ConfigError(f"law.quadrifolium_{key}", "required (or law.leader_path)")
            if self.leader_offset != (0.0, 0.0):
                raise ConfigError("law.leader_offset", "only with law.leader_path")
        elif quadrifolium != (None, None):
            raise ConfigError("law.leader_path", "give it or the quadrifolium keys, not both")
        else:
            self.leader_path.check("law.leader_path")
        if self.leader > n:
            raise ConfigError("law.leader", f"robot {self.leader} does not exist (N = {n})")
        check_edges(
            self.edges,
            n,
            lambda e: (
                (".to", "the leader receives no formation edge") if e.to == self.leader else None
            ),
        )
        graph = self.graph(n)
        if missing := graph.unreachable():
            names = ", ".join(f"R{i + 1}" for i in missing)
            raise ConfigError(
                "law.edges", f"no spanning tree rooted at the leader: {names} unreachable"
            )
        shape = static_formation(graph, [(e.source - 1, e.to - 1, e.c) for e in self.edges])
        if shape is None:
            raise ConfigError(
                "law.edges", "labels c_ji contradict each other: no formation has them all"
            )
        gaps = np.linalg.norm(shape[:, None] - shape[None, :], axis=-1)[np.triu_indices(n, 1)]
        if n > 1 and (1 - self.mu_amplitude) * gaps.min() <= self.d:
            raise ConfigError(
                "law.d",
                f"must be below the smallest distance of the scaled formation "
                f"{(1 - self.mu_amplitude) * gaps.min():.3f} m (Remark 1)",
            )
        if robots.initial_poses is not None:
            gap = min_front_point_gap(np.array(robots.initial_poses), self.front_point)
            if gap < self.d:
                raise ConfigError(
                    "robots.initial_poses",
                    f"two front points start {gap:.3f} m apart, closer than d (Assumption 2)",
                )


def task(task: Task, law: dict, robots: Robots) -> dict:
    """The task as this law's table: its one pinned robot leads, tracking the task's path moved
    to its place (m(t) = p_0(t) + c_n); every other edge j -> i carries c_ji = c_i - c_j, in the
    world frame, and mu(t) = 1 (a task's formation neither turns nor breathes); the file gives
    the gains, the front point and d. The edges into the leader and the edges' weights w are
    dropped: (23) has the leader hear no one, and (7) averages its neighbours uniformly."""
    if len(task.pins) != 1:
        raise ConfigError("task.pins", "seed 001's law has one leader robot: pin exactly one")
    (lead,) = task.pins
    places = task.formation
    edges = [
        {"from": e.source, "to": e.to,
         "c": [places[e.to - 1][0] - places[e.source - 1][0],
               places[e.to - 1][1] - places[e.source - 1][1]]}
        for e in task.edges
        if e.to != lead
    ]  # fmt: skip
    if "front_point" not in law and robots.front_point is not None:  # the task's steered point
        law = {**law, "front_point": robots.front_point}
    values = {"leader": lead, "edges": edges, "leader_path": task.leader.model_dump(),
              "leader_offset": list(places[lead - 1]), "formation_frame": "world",
              "mu_amplitude": 0.0}  # fmt: skip
    return task.fill(law, values, also=("quadrifolium_amplitude", "quadrifolium_period"))


CONFIG = TvfConfig
TASK = task
