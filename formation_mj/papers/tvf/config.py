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
    quadrifolium_amplitude: Positive
    quadrifolium_period: Positive
    mu_amplitude: Annotated[float, Strict(), Field(ge=0, lt=1, allow_inf_nan=False)]

    def graph(self, n: int) -> FormationGraph:
        """The formation graph, 0-based."""
        return FormationGraph.from_edges(
            n, [(e.source - 1, e.to - 1) for e in self.edges], self.leader - 1
        )

    def check(self, robots: Robots, run: Run) -> None:
        """Consistency with the team: edges, spanning tree, labels, Remark 1, Assumption 2."""
        n = robots.n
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


CONFIG = TvfConfig
