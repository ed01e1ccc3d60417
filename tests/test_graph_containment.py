"""Seed 004 containment weights: -L3^{-1} L2 (Lemma 1, eq. (6)) for the three Fig. 4 topologies.

Robots are 1-based as in the paper: 0 is the virtual leader, 1..6 the masters, 7..14 the slaves. The
edge lists are the ones in /work/shared/notes/seed-004-topologies.md (Figs. 3-4 are lost).
"""

import numpy as np
import pytest

from formation_mj.graph import FormationGraph, containment_weights

M, N = 6, 14  # masters, robots (leader excluded)

# Shared by all three cases: the leader pins every master (b_i = 1), masters in a directed ring.
_PIN = [(0, i, 1.0) for i in range(1, 7)]
_RING = [(1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0), (4, 5, 1.0), (5, 6, 1.0), (6, 1, 1.0)]
_SLAVE_RING = [(7, 8, 1.0), (8, 9, 1.0), (9, 10, 1.0), (10, 11, 1.0), (11, 12, 1.0), (12, 13, 1.0),
               (13, 14, 1.0), (14, 7, 1.0)]  # fmt: skip

# (from, to, w): information flows from robot `from` to robot `to` with weight omega_{to,from} = w.
DESIGNS = {
    # (a) gateways 7 and 11 hear all six masters equally; the rest hear only slaves.
    "a": _PIN
    + _RING
    + [(j, 7, 1.0) for j in range(1, 7)]
    + [(j, 11, 1.0) for j in range(1, 7)]
    + _SLAVE_RING
    + [(10, 14, 0.5)],
    # (b) only master 2 talks to slaves (to 7 and 10); slaves in a bidirectional chain 7 <-> ... <-> 14.
    "b": _PIN
    + _RING
    + [(2, 7, 1.0), (2, 10, 1.0)]
    + [(k, k + 1, 1.0) for k in range(7, 14)]
    + [(k + 1, k, 1.0) for k in range(7, 14)],
    # (c) only master 3 talks to one slave (12); a slave cycle 12 -> 13 -> 14 -> 12 and two branches.
    "c": _PIN
    + _RING
    + [(3, 12, 2.0)]
    + [(12, 13, 1.0), (13, 14, 1.0), (14, 12, 1.0)]
    + [(12, 7, 0.5), (7, 8, 1.0), (8, 9, 1.0), (9, 10, 1.0), (12, 11, 1.0), (11, 10, 0.5)],
}
EXPECTED = {
    "a": np.full(M, 1.0 / 6.0),
    "b": np.eye(M)[1],  # gamma_2 = 1
    "c": np.eye(M)[2],  # gamma_3 = 1
}


def full_adjacency(edges: list[tuple[int, int, float]]) -> np.ndarray:
    """(15, 15) adjacency with the leader as node 0: a[to, from] = w."""
    a = np.zeros((N + 1, N + 1))
    for j, i, w in edges:
        assert a[i, j] == 0.0, f"duplicate edge {j} -> {i}"
        a[i, j] = w
    return a


def robots(edges: list[tuple[int, int, float]]) -> np.ndarray:
    """(14, 14) adjacency of the robots 1..14 (0-based 0..13, masters first), leader dropped."""
    return full_adjacency(edges)[1:, 1:]


@pytest.mark.parametrize("case", sorted(DESIGNS))
def test_gamma_rows_exact(case):
    gamma = containment_weights(robots(DESIGNS[case]), M)
    assert gamma.shape == (N - M, M)
    np.testing.assert_allclose(gamma, np.tile(EXPECTED[case], (N - M, 1)), rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", sorted(DESIGNS))
def test_lemma1_block_form_and_properties(case):
    lap = FormationGraph(robots(DESIGNS[case]), leader=0).laplacian  # eq. (4), leader excluded
    assert not lap[:M, M:].any()  # eq. (6): upper-right block is 0
    l2, l3 = lap[M:, :M], lap[M:, M:]
    assert abs(np.linalg.det(l3)) > 1e-9
    gamma = -np.linalg.solve(l3, l2)
    assert (gamma >= -1e-12).all()
    np.testing.assert_allclose(gamma.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(containment_weights(robots(DESIGNS[case]), M), gamma, atol=1e-15)


@pytest.mark.parametrize("case", sorted(DESIGNS))
def test_spanning_tree_rooted_at_leader(case):
    a = full_adjacency(DESIGNS[case])
    assert FormationGraph(a, leader=0).unreachable() == []
    np.testing.assert_array_equal(a[1 : M + 1, 0], 1.0)  # Assumption 1: b_i = 1 for every master
    assert not a[M + 1 :, 0].any()  # the leader talks to masters only
    assert not a[0].any()  # the leader is neighbourless


def test_case_a_exercises_slave_to_slave_propagation():
    a = robots(DESIGNS["a"])
    hears_masters = [i + 1 for i in range(M, N) if a[i, :M].any()]
    assert hears_masters == [7, 11]  # six of the eight slaves hear no master directly


def test_small_hand_example():
    # master 0 (w 1) and master 1 (w 3) -> slave 2; slave 3 averages slave 2 only.
    a = np.zeros((4, 4))
    a[2, 0], a[2, 1], a[3, 2] = 1.0, 3.0, 2.0
    np.testing.assert_allclose(containment_weights(a, 2), [[0.25, 0.75], [0.25, 0.75]], atol=1e-15)


def test_master_receiving_from_slave_raises():
    a = robots(DESIGNS["b"])
    a[0, 8] = 1.0  # master 1 hears slave 9
    with pytest.raises(ValueError, match="masters receive from slaves"):
        containment_weights(a, M)


@pytest.mark.parametrize(
    "cut",
    [
        [14],  # slave 14 with no incoming edge at all
        [13, 14],  # slaves 13 <-> 14 hear only each other: a closed cycle, L3 singular
    ],
)
def test_slave_unreachable_from_masters_raises(cut):
    a = robots(DESIGNS["b"])
    keep = [t - 1 for t in cut]  # 0-based
    for s in keep:  # the cut slaves keep only the edges among themselves
        row = np.zeros(N)
        row[keep] = a[s, keep]
        a[s] = row
    with pytest.raises(ValueError, match=r"no directed path from any master.*L3 is singular"):
        containment_weights(a, M)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="square"):
        containment_weights(np.zeros((3, 4)), 1)
    with pytest.raises(ValueError, match="n_masters"):
        containment_weights(np.zeros((3, 3)), 3)
    a = np.zeros((3, 3))
    a[2, 0] = -1.0
    with pytest.raises(ValueError, match="nonnegative"):
        containment_weights(a, 1)


@pytest.mark.parametrize("case", sorted(DESIGNS))
def test_scenarios_carry_these_designs(case):
    """The shipped scenarios' graphs are the designs tested here (the leader's edges as pinning)."""
    from formation_mj import spec

    law = spec.load(f"taskspace-case-{case}").law
    edges = [(0, i + 1, b) for i, b in enumerate(law.pinning)]
    edges += [(e.source, e.to, e.w) for e in law.edges]
    assert sorted(edges) == sorted(DESIGNS[case])
