"""Directed formation graphs: adjacency, Laplacian, leader pinning, reachability.

Convention (seed 001, Definitions 1-2): an edge (R_j, R_i) carries information from j to i, and
``adjacency[i, j] = 1``. Robots are 0-based here; scenario files are 1-based.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FormationGraph:
    """A directed graph over N robots with one leader.

    Attributes:
        adjacency: (N, N) a_ij, weight of the information robot i receives from robot j.
        leader: index of the leader (0-based).
    """

    adjacency: np.ndarray
    leader: int

    @classmethod
    def from_edges(cls, n: int, edges: list[tuple[int, int]], leader: int) -> "FormationGraph":
        """Graph from 0-based (j, i) pairs, information flowing from j to i."""
        adjacency = np.zeros((n, n))
        for j, i in edges:
            adjacency[i, j] = 1.0
        return cls(adjacency, leader)

    @property
    def n(self) -> int:
        """Number of robots."""
        return self.adjacency.shape[0]

    @property
    def in_degree(self) -> np.ndarray:
        """(N,) g_i = card(N_i), eq. (5)."""
        return self.adjacency.sum(axis=1)

    @property
    def laplacian(self) -> np.ndarray:
        """(N, N) L(G) = Delta - A_d, eq. (4)."""
        return np.diag(self.in_degree) - self.adjacency

    @property
    def averaging(self) -> np.ndarray:
        """(N, N) Lambda A_d: row i averages the states robot i receives (rows of the leader are 0)."""
        g = self.in_degree
        return np.divide(
            self.adjacency, g[:, None], out=np.zeros_like(self.adjacency), where=g[:, None] > 0
        )

    @property
    def pinned_laplacian(self) -> np.ndarray:
        """(N, N) A = Lambda L(G) + Gamma, Gamma = e_n e_n^T: the matrix of the closed loop (13)."""
        a = np.eye(self.n) - self.averaging
        a[self.leader] = 0.0
        a[self.leader, self.leader] = 1.0
        return a

    def unreachable(self) -> list[int]:
        """Robots with no directed path from the leader (Assumption 1 fails for them), 0-based."""
        seen = {self.leader}
        frontier = [self.leader]
        while frontier:
            j = frontier.pop()
            for i in np.flatnonzero(self.adjacency[:, j]):
                if int(i) not in seen:
                    seen.add(int(i))
                    frontier.append(int(i))
        return [i for i in range(self.n) if i not in seen]


def static_formation(
    graph: FormationGraph, labels: list[tuple[int, int, tuple[float, float]]]
) -> np.ndarray | None:
    """Positions of the static formation relative to the leader, or None if the labels disagree.

    Args:
        graph: the formation graph.
        labels: (j, i, c_ji) with c_ji = R_i - R_j [m].

    Returns:
        (N, 2) positions [m] with the leader at the origin, or None when no placement satisfies every
        label (a cycle whose labels do not sum to zero).
    """
    rows, rhs = [], []
    for j, i, c in labels:
        row = np.zeros(graph.n)
        row[i], row[j] = 1.0, -1.0
        rows.append(row)
        rhs.append(c)
    pin = np.zeros(graph.n)
    pin[graph.leader] = 1.0
    a = np.vstack([*rows, pin])
    b = np.vstack([*rhs, [0.0, 0.0]])
    x, *_ = np.linalg.lstsq(a, b, rcond=None)
    return x if np.allclose(a @ x, b, atol=1e-9) else None
