"""Seed 002's ``[law]`` table: the reconstructed distributed-observer law, its graph and its leader.

The dissertation (§3.6-§3.9) names the symbols, not the law: the gains are those of the
reconstruction (``shared/notes/seed-002-observer-law.md``). rho_i and beta_i, whose roles the text
does not show, belong to no reconstructed term and have no key; k_v is the wheel motors' velocity
servo (``mjcf/diffdrive.xml``, kv), a part of the MuJoCo plant, not of the law.
"""

from typing import Literal

import numpy as np
from pydantic import Field

from formation_mj.errors import ConfigError
from formation_mj.graph import FormationGraph
from formation_mj.schema import (
    MAX_ROBOTS,
    Count,
    Finite,
    Frozen,
    LawConfig,
    NonNegative,
    Positive,
    Robots,
    Run,
    Task,
    Vec2,
    WeightedEdge,
    check_edges,
)

# Named topologies over robots 1..N: the dissertation's "several communication topologies",
# each pinned as named (the leader is heard by the pinned robots only).
Topology = Literal[
    "chain", "cycle", "ring", "star", "complete", "ring-2pin", "cycle-allpin", "custom"
]


def topology_edges(name: str, n: int) -> tuple[list[tuple[int, int]], list[int]]:
    """0-based (j, i) edges (i hears j) and pinned robots of a named topology over n robots.

    chain: 1 -> 2 -> ... -> N, pinned at 1; cycle: the chain closed by N -> 1, pinned at 1;
    ring: the cycle both ways (undirected), pinned at 1; star: 1 -> every other robot, pinned at
    1; complete: every ordered pair, pinned at 1; ring-2pin: the ring pinned at 1 and 1 + N // 2
    (opposite robots); cycle-allpin: the cycle with every robot pinned.
    """
    chain = [(k, k + 1) for k in range(n - 1)]
    cycle = [*chain, (n - 1, 0)]
    ring = sorted({*cycle, *((i, j) for j, i in cycle)})
    edges = {
        "chain": chain,
        "cycle": cycle,
        "ring": ring,
        "ring-2pin": ring,
        "star": [(0, i) for i in range(1, n)],
        "complete": [(j, i) for i in range(n) for j in range(n) if i != j],
        "cycle-allpin": cycle,
    }[name]
    pins = {"ring-2pin": sorted({0, n // 2}), "cycle-allpin": list(range(n))}.get(name, [0])
    return edges, pins


# The keys each path reads (a key set for another path is refused, not ignored).
USED = {
    "circle": {"path", "start", "speed", "turn_rate"},
    "line": {"path", "start", "speed"},
    "eight": {"path", "start", "size", "period"},
    "quadrifolium": {"path", "start", "size", "period"},
}


class Leader(Frozen):
    """The virtual leader q_0 = (x_0, y_0, theta_0) of (3.10), driven by (v_0, omega_0).

    Attributes:
        path: ``circle`` (v_0, omega_0 constant), ``eight`` (a lemniscate of Gerono,
            x = a sin(w t), y = a sin(w t) cos(w t): omega_0 changes sign twice a lap), ``line``
            (omega_0 = 0: not persistently exciting) or ``quadrifolium`` (seed 001's
            m(t) = a sin(2 w t) [cos w t, sin w t] about ``start``, beyond the text: a shared
            task's leader).
        start: x_0 [m], y_0 [m], theta_0 [rad] at t = 0 (the eight: its centre and the heading of
            its axis; the leader starts there heading pi / 4 off the axis).
        speed: v_0 of the circle and the line [m/s].
        turn_rate: omega_0 of the circle [rad/s] (not 0: that is the line).
        size: a, the eight's half-width (the quadrifolium's lobe length) [m].
        period: 2 pi / w, the time of one lap of the eight (or the quadrifolium) [s].
    """

    path: Literal["circle", "eight", "line", "quadrifolium"]
    start: tuple[Finite, Finite, Finite] = (0.0, 0.0, 0.0)
    speed: Positive = 1.0
    turn_rate: Finite = 0.5
    size: Positive = 2.0
    period: Positive = 60.0


class ObserverConfig(LawConfig):
    """Seed 002, reconstructed: distributed observers zeta_1i (of omega_0) and zeta_2i (of v_0),
    and the chained-form control (omega_i, v_i) of every robot.

    Attributes:
        k_omega: heading gain of omega_i = zeta_1i - k_omega e_1i [1/s].
        k_zeta: observer gain [1/s].
        mu: leader pinning strength mu_i of the observers, the same for every robot.
        k1: z_2 gain of v_i [1/s].
        k2: z_3 gain of v_i (>= 0).
        topology: a named graph (``topology_edges``) or ``custom`` (``edges`` and ``pins``).
        edges: the custom graph, information ``from`` -> ``to`` with weight a_ij = w.
        pins: the custom graph's pinned robots (b_i > 0), 1-based.
        edge_weight: every a_ij of a named topology (scales L).
        pin_weight: every b_i > 0 (scales B); doubling both doubles every eigenvalue of L + B.
        offsets: p_i = (p_xi, p_yi) of each robot in the formation, world frame, summing to the
            centroid (0, 0) of (3.6) [m].
        leader: the virtual leader's path.
    """

    kind: Literal["observer"]
    k_omega: Positive
    k_zeta: Positive
    mu: Positive
    k1: Positive
    k2: NonNegative
    topology: Topology
    edges: tuple[WeightedEdge, ...] = ()
    pins: tuple[Count, ...] = ()
    edge_weight: Positive = 1.0
    pin_weight: Positive = 1.0
    offsets: tuple[Vec2, ...] = Field(min_length=1, max_length=MAX_ROBOTS)
    leader: Leader

    def graph(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(N, N) adjacency a_ij (i hears j) and (N,) pinning b_i."""
        a, b = np.zeros((n, n)), np.zeros(n)
        if self.topology == "custom":
            for e in self.edges:
                a[e.to - 1, e.source - 1] = e.w
            b[[p - 1 for p in self.pins]] = self.pin_weight
        else:
            edges, pins = topology_edges(self.topology, n)
            for j, i in edges:
                a[i, j] = self.edge_weight
            b[pins] = self.pin_weight
        return a, b

    def check(self, robots: Robots, run: Run) -> None:
        """The offsets fit the team and (3.6); the graph has a spanning tree rooted at the leader."""
        n = robots.n
        if len(self.offsets) != n:
            raise ConfigError("law.offsets", f"{len(self.offsets)} offsets for {n} robots")
        centroid = np.mean(self.offsets, axis=0)
        if np.hypot(*centroid) > 1e-9:
            raise ConfigError(
                "law.offsets",
                f"must sum to the formation's centroid (0, 0) (3.6): their mean is "
                f"({centroid[0]:.4g}, {centroid[1]:.4g}) m",
            )
        if self.topology == "custom":
            if not self.pins:
                raise ConfigError("law.pins", "no robot hears the leader: pin at least one")
            check_edges(self.edges, n)
            for k, p in enumerate(self.pins):
                if p > n:
                    raise ConfigError(f"law.pins.{k}", f"robot {p} does not exist (N = {n})")
            if len(set(self.pins)) != len(self.pins):
                raise ConfigError("law.pins", "a robot is pinned twice")
        else:
            for key in ("edges", "pins"):
                if getattr(self, key):
                    raise ConfigError(
                        f"law.{key}", f"only with topology = 'custom', not {self.topology!r}"
                    )
            if n < 3 and self.topology in ("cycle", "ring", "ring-2pin", "cycle-allpin"):
                raise ConfigError("law.topology", f"a {self.topology} needs at least 3 robots")
        if missing := unreachable(*self.graph(n)):
            names = ", ".join(f"R{i + 1}" for i in missing)
            raise ConfigError(
                "law.pins" if self.topology == "custom" else "law.topology",
                f"no spanning tree rooted at the leader: {names} hear it through no path",
            )
        lead = self.leader
        if lead.path == "circle" and lead.turn_rate == 0:
            raise ConfigError("law.leader.turn_rate", "0 is the line: use path = 'line'")
        if unused := sorted(lead.model_fields_set - USED[lead.path]):
            raise ConfigError(f"law.leader.{unused[0]}", f"not used by the {lead.path}")
        if lead.path == "quadrifolium" and lead.start[2] != 0:
            raise ConfigError("law.leader.start", "the quadrifolium is not turned: heading 0")


def task(task: Task, law: dict, robots: Robots) -> dict:
    """The task as this law's table: the task's graph as a ``custom`` topology with its pins, the
    places about their centroid as the offsets (3.6), and the leader moved to that centroid (the
    law's virtual leader is the formation's centre); the file gives the gains."""
    places = np.array(task.formation, dtype=float)
    centre = places.mean(axis=0)
    path = task.leader
    x, y, heading = path.start
    if path.path == "orbit":
        leader = {"path": "circle", "speed": path.speed, "turn_rate": path.turn_rate}
    else:
        leader = {"path": "quadrifolium", "size": path.amplitude, "period": path.period}
    leader["start"] = [x + centre[0], y + centre[1], heading]
    values = {"topology": "custom", "edges": task.edge_tables(), "pins": list(task.pins),
              "offsets": (places - centre).tolist(), "leader": leader}  # fmt: skip
    return task.fill(law, values, also=("edge_weight", "pin_weight"))


def unreachable(a: np.ndarray, b: np.ndarray) -> list[int]:
    """Robots (0-based) with no directed path from the leader, given a_ij (i hears j) and b_i:
    the leader as node N, heard by the pinned robots."""
    n = len(b)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = a, b
    return [i for i in FormationGraph(aug, leader=n).unreachable() if i < n]


CONFIG = ObserverConfig
TASK = task
