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


def containment_weights(adjacency: np.ndarray, n_masters: int) -> np.ndarray:
    """Containment weights -L3^{-1} L2 of the slaves over the masters (seed 004, Lemma 1, eq. (6)).

    The robots are ordered masters first: 0..m-1 are the masters, m..n-1 the slaves; the virtual leader
    is not part of ``adjacency`` (its weights b_i only pin the masters, Assumption 1). With the weighted
    Laplacian L = Delta - A of the n robots (l_ii = sum_{j != i} omega_ij, l_ij = -omega_ij),
    Assumptions 1-2 give the block lower-triangular form (6)

        L = [[L1, 0 ], [L2, L3]],   L1: (m, m), L2: (n - m, m), L3: (n - m, n - m),

    the zero block meaning the masters receive nothing from the slaves. L3 is invertible when every
    slave has a directed path from some master, and then, since L 1_n = 0 gives L2 1_m + L3 1_{n-m} = 0,

        Gamma = -L3^{-1} L2,   Gamma >= 0,   Gamma 1_m = 1_{n-m}   (Lemma 1, Appendix A).

    Row k of Gamma holds the weights gamma_j of Definition 2, eq. (8), for slave m + k: at steady state
    x_{m+k} - eta_{m+k} = sum_j Gamma[k, j] x_j over the masters j.

    Args:
        adjacency: (n, n) omega_ij >= 0, weight of the information robot i receives from robot j,
            0-based, masters first; the diagonal is ignored.
        n_masters: m, the number of masters, 1 <= m < n.

    Returns:
        (n - m, m) Gamma = -L3^{-1} L2, rows indexed by slave (0 = robot m), columns by master.

    Raises:
        ValueError: if the matrix is not square or has negative weights, if m is out of range, if a
            master receives from a slave (L is not of the form (6)), if some slave has no directed
            path from a master (L3 singular), or if the result is not nonnegative with unit row sums.
    """
    a = np.array(adjacency, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"adjacency must be square (n, n), got shape {a.shape}")
    n, m = a.shape[0], int(n_masters)
    if not 1 <= m < n:
        raise ValueError(f"n_masters must satisfy 1 <= m < n = {n}, got {n_masters}")
    np.fill_diagonal(a, 0.0)
    if np.any(a < 0) or not np.all(np.isfinite(a)):
        raise ValueError("adjacency weights must be finite and nonnegative")
    back = np.argwhere(a[:m, m:] != 0)
    if back.size:
        pairs = ", ".join(f"master {i} <- slave {j + m}" for i, j in back[:5])
        raise ValueError(
            "masters receive from slaves, so L is not block lower-triangular as in eq. (6) "
            f"(0-based: {pairs}{', ...' if len(back) > 5 else ''})"
        )
    # Reachability from the masters: a super-root feeding every master, then FormationGraph's search.
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:m, n] = 1.0
    cut = [i for i in FormationGraph(aug, leader=n).unreachable() if i >= m]
    if cut:
        raise ValueError(
            f"slaves {cut} (0-based) have no directed path from any master, so L3 is singular "
            "(Assumption 2 fails)"
        )
    lap = np.diag(a.sum(axis=1)) - a
    l2, l3 = lap[m:, :m], lap[m:, m:]
    try:
        gamma = -np.linalg.solve(l3, l2)
    except np.linalg.LinAlgError as exc:  # pragma: no cover - excluded by the reachability check
        raise ValueError(f"L3 is singular: {exc}") from exc
    tol = 1e-9 * max(1.0, float(np.abs(gamma).max(initial=0.0)))
    if np.any(gamma < -tol) or not np.allclose(gamma.sum(axis=1), 1.0, atol=1e-9):
        raise ValueError(
            "-L3^{-1} L2 is not nonnegative with unit row sums (Lemma 1); L3 is ill-conditioned "
            f"(cond {np.linalg.cond(l3):.3g})"
        )
    return gamma
