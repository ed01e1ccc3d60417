"""Seed 003: the arcs of S^1 behind the pause-and-go estimator (eqs. (4)-(5), (9)-(10), Alg. 2)."""

import itertools
import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from formation_mj.papers.pausego.arcs import Arcs, rem, wrap

PI = math.pi
TAU = math.tau
SETTINGS = settings(max_examples=200, derandomize=True, deadline=None)

# Values hypothesis likes to hit (0, the seam, whole turns) come up with bounded floats anyway.
reals = st.floats(-10.0, 10.0, allow_nan=False)
pairs = st.tuples(reals, reals).map(sorted).map(tuple)
arcs = st.lists(pairs, max_size=4).map(lambda ps: Arcs.of(*ps))
unit = st.floats(0.0, 1.0)


def probes(*sets: Arcs) -> list[float]:
    """Points at which to compare memberships: the ends of every piece, their mirrors, midpoints
    and the seam. The set operations are exact, so the ends themselves must agree too."""
    xs = [0.0, PI, -PI, 1.0, -2.5]
    for a in sets:
        for lo, hi in a.pieces:
            xs += [lo, hi, -lo, -hi, (lo + hi) / 2, lo - 1e-9, hi + 1e-9]
    return xs


def point_in(a: Arcs, i: int, t: float) -> float:
    """A point of a: the fraction t along its piece number i (mod the number of pieces)."""
    lo, hi = a.pieces[i % len(a.pieces)]
    return min(max(lo + t * (hi - lo), lo), hi)


def gap(a: Arcs) -> float:
    """The least gap between two distinct arcs of a along the circle (inf for one arc or none)."""
    if a.count < 2:
        return math.inf
    ps = a.pieces
    gaps = [b[0] - p[1] for p, b in itertools.pairwise(ps)]
    gaps.append((ps[0][0] + PI) + (PI - ps[-1][1]))  # across the seam (0 if they join there)
    return min(g for g in gaps if g > 0)


# -- wrap and the seam ------------------------------------------------------------------------


def test_rem_maps_into_half_open_interval_and_is_exact():
    assert rem is wrap
    assert rem(PI) == -PI and rem(-PI) == -PI
    assert rem(0.0) == 0.0 and rem(TAU) == 0.0
    assert rem(3 * PI) == -PI and rem(-3 * PI) == -PI
    assert rem(7.0) == 7.0 - TAU  # exact: no rounding from the subtraction
    assert rem(-0.5) == -0.5 and rem(1e-300) == 1e-300


def test_arc_across_the_seam_is_two_pieces_and_one_arc():
    a = Arcs.of((3.0, 3.5))
    assert a.pieces == ((-PI, 3.5 - TAU), (3.0, PI))
    assert a.count == 1 and len(a.pieces) == 2
    assert a.width == pytest.approx(0.5, abs=1e-15)
    assert a.contains(PI) and a.contains(-PI) and a.contains(3.2) and a.contains(-3.0)
    assert not a.contains(0.0)
    assert Arcs.of((3.0 - TAU, 3.5 - TAU)) == a  # the same arc one turn down
    assert a.hull() == (-PI, PI)  # the linear hull of a seam arc spans [-pi, pi]
    assert a.nearest() == TAU - 3.5  # its end 3.5 is the point nearest 0, across the seam


def test_full_and_empty():
    full, empty = Arcs.full(), Arcs.empty()
    assert full.pieces == ((-PI, PI),) and empty.pieces == ()
    assert full.width == TAU and empty.width == 0.0
    assert full.count == 1 and empty.count == 0
    assert bool(full) and not bool(empty) and empty.is_empty and not full.is_empty
    assert Arcs.of((-PI, PI)) == full == Arcs.of((5.0, 5.0 + TAU)) == Arcs.of((0, 100))
    assert Arcs.of() == empty and (full & empty) == empty and (full | empty) == full
    assert -full == full and -empty == empty
    assert empty.hull() is None and empty.nearest() == math.inf
    assert full.hull() == (-PI, PI) and full.nearest() == 0.0
    assert not empty.contains(0.0, tol=1.0) and full.contains(123.4)
    assert repr(full) == "Arcs.full()" and repr(empty) == "Arcs.empty()"


def test_of_merges_overlapping_and_touching_and_keeps_gaps():
    assert Arcs.of((0.0, 1.0), (0.5, 2.0)).pieces == ((0.0, 2.0),)
    assert Arcs.of((0.0, 1.0), (1.0, 2.0)).pieces == ((0.0, 2.0),)  # touching exactly
    assert Arcs.of((1.0, 2.0), (-1.0, 0.0)).pieces == ((-1.0, 0.0), (1.0, 2.0))
    assert Arcs.of((0.0, 1.0), (math.nextafter(1.0, 2), 2.0)).count == 2  # no tolerance
    assert Arcs.of((0.1, 0.3)).pieces == ((0.1, 0.3),)  # kept bit for bit
    # Pieces at either side of the seam join into one arc; a seam point is stored once.
    assert Arcs.of((2.0, PI), (-PI, -2.0)).count == 1
    assert Arcs.of((PI, PI)).pieces == ((-PI, -PI),) == Arcs.of((-PI, -PI)).pieces
    assert Arcs.of((1.0, PI), (PI, PI)).pieces == ((1.0, PI),)
    assert Arcs.of((-1.0, 1.0), (TAU - 0.5, TAU + 2.0)).pieces == ((-1.0, 2.0),)


def test_of_and_constructor_reject_bad_input():
    for bad in [(1.0, 0.0), (math.nan, 1.0), (0.0, math.inf), (-math.inf, 0.0)]:
        with pytest.raises(ValueError):
            Arcs.of(bad)
    with pytest.raises(ValueError):
        Arcs.empty().shift(1.0, 0.0)
    with pytest.raises(ValueError):
        Arcs(((1.0, 2.0), (0.0, 0.5)))  # not sorted
    with pytest.raises(ValueError):
        Arcs(((0.0, 1.0), (1.0, 2.0)))  # touching: not canonical
    with pytest.raises(ValueError):
        Arcs(((0.0, 4.0),))  # outside [-pi, pi]
    with pytest.raises(ValueError):
        Arcs(((PI, PI),))  # the seam point is (-pi, -pi)


def test_intersection_at_the_seam_is_exact():
    # One set holds the seam as pi, the other as -pi: they meet in that one point.
    meet = Arcs.of((1.0, PI)) & Arcs.of((-PI, -1.0))
    assert meet.pieces == ((-PI, -PI),) and meet.count == 1 and meet.width == 0.0
    assert meet.contains(PI) and meet.contains(-PI) and meet.nearest() == PI
    seam_arc = Arcs.of((3.0, 3.5))
    assert (seam_arc & Arcs.of((-PI, 0.0))).pieces == ((-PI, 3.5 - TAU),)
    assert (seam_arc & Arcs.of((3.1, 3.3))) == Arcs.of((3.1, 3.3))
    assert (Arcs.of((0.0, 1.0)) & Arcs.of((1.0, 2.0))).pieces == ((1.0, 1.0),)


def test_shift_that_wraps_and_that_fills():
    a = Arcs.of((2.0, 3.0))
    s = a.shift(0.5, 0.5)
    assert s.count == 1 and len(s.pieces) == 2 and s.contains(PI)
    assert s.width == pytest.approx(1.0, abs=1e-14)
    assert s.pieces[1] == (2.5, PI)
    assert a.shift(-0.5, 1.0).width == pytest.approx(2.5, abs=1e-14)
    assert a.shift(0.0, TAU - 1.0) == Arcs.full()  # width 1 + (2 pi - 1) covers the circle
    assert a.shift(0.0, TAU - 1.5).count == 1
    # Two arcs whose growth closes the gaps between them fill the circle too.
    assert Arcs.of((0.0, 1.0), (PI, PI + 1.0)).shift(-2.5, 0.0) == Arcs.full()
    # An arc across the seam moves as one arc, so rounding cannot open a gap at the seam.
    seam_arc = Arcs.of((3.0, 3.5))
    for y in [0.1, -0.1, 1e-17, 2.0, -3.3, 17.0]:
        assert seam_arc.shift(y, y).count == 1
    assert Arcs.empty().shift(-1.0, 1.0) == Arcs.empty()


def test_hull_and_nearest():
    a = Arcs.of((0.5, 1.0), (-2.0, -1.5))
    assert a.hull() == (-2.0, 1.0)
    assert a.nearest() == 0.5
    assert Arcs.of((-0.3, 0.2)).nearest() == 0.0  # holds 0
    assert Arcs.of((-1.0, -0.25)).nearest() == 0.25
    assert Arcs.of((0.0, 0.0)).nearest() == 0.0


def test_mirror_and_repr_round_trip():
    a = Arcs.of((0.5, 1.0), (3.0, 3.5))
    m = -a
    assert m == Arcs.of((-1.0, -0.5), (-3.5, -3.0))
    assert -m == a and m.count == a.count == 2
    assert eval(repr(a), {"Arcs": Arcs}) == a
    assert (-Arcs.of((0.0, 0.0))).pieces == ((0.0, 0.0),)
    assert str(-Arcs.of((0.0, 1.0))) == "Arcs.of((-1.0, 0.0))"  # no -0.0


# -- properties -------------------------------------------------------------------------------


@SETTINGS
@given(arcs, arcs, st.lists(unit, max_size=4), st.lists(st.integers(0, 7), max_size=4))
def test_intersection_never_grows_and_lies_in_both(a, b, ts, idx):
    c = a & b
    assert c.width <= min(a.width, b.width) + 1e-12
    assert c == b & a
    for i, t in zip(idx, ts, strict=False):
        if c:
            x = point_in(c, i, t)
            assert a.contains(x) and b.contains(x)


@SETTINGS
@given(arcs, arcs, st.lists(reals, max_size=8))
def test_membership_of_intersection_and_union_is_exact(a, b, xs):
    both, either = a & b, a | b
    assert a | b == b | a
    for x in probes(a, b) + xs:
        in_a, in_b = a.contains(x), b.contains(x)
        assert (in_a and in_b) == both.contains(x), x
        assert (in_a or in_b) == either.contains(x), x


@SETTINGS
@given(arcs, st.lists(reals, max_size=8))
def test_mirror_preserves_membership_width_and_count(a, xs):
    m = -a
    for x in probes(a) + xs:
        assert a.contains(x) == m.contains(-x), x
    assert m.width == pytest.approx(a.width, abs=1e-12)
    assert m.count == a.count
    assert -m == a


@SETTINGS
@given(arcs, reals)
def test_shift_by_a_point_preserves_width_and_count(a, y):
    assume(gap(a) > 1e-9)  # an arc an ulp from the next may merge with it by rounding
    s = a.shift(y, y)
    assert s.width == pytest.approx(a.width, abs=1e-12)
    assert s.count == a.count


@SETTINGS
@given(arcs, reals, st.floats(0.0, 8.0), st.lists(st.tuples(st.integers(0, 7), unit, unit)))
def test_shift_by_an_interval_grows_soundly(a, lo, length, samples):
    hi = lo + length
    s = a.shift(lo, hi)
    assert s.width >= a.width - 1e-12
    assert s.width <= a.width + a.count * (hi - lo) + 1e-12
    for i, t, u in samples:
        if a:
            x, y = point_in(a, i, t), lo + u * (hi - lo)
            assert s.contains(x + y, tol=1e-9), (x, y)


@SETTINGS
@given(arcs)
def test_count_hull_nearest_and_repr(a):
    assert a.count <= len(a.pieces)
    assert (a.count >= 1) == (not a.is_empty) == bool(a)
    assert eval(repr(a), {"Arcs": Arcs}) == a
    if a.is_empty:
        assert a.hull() is None and a.nearest() == math.inf
        return
    lo, hi = a.hull()
    assert all(lo <= p <= q <= hi for p, q in a.pieces)
    d = a.nearest()
    assert all(d <= abs(x) for x in probes(a) if a.contains(x))
    assert a.contains(d) or a.contains(-d)  # and it is attained


@SETTINGS
@given(arcs, st.integers(0, 7), unit, reals, st.floats(0.0, 3.0), unit)
def test_prediction_contains_the_true_phase(prior, i, t, lo, length, u):
    """Eqs. (9)-(10): a true phase xi in the prior and a true input y in [lo, hi] give a true
    next phase xi + y inside the predicted set prior + [lo, hi]."""
    assume(prior)
    hi = lo + length
    xi, y = point_in(prior, i, t), lo + u * length
    assert prior.shift(lo, hi).contains(xi + y, tol=1e-9)


R, R_V = 0.7, 1.0
PHI_V = 2 * math.asin(R_V / (2 * R))


def reading_set(d_meas: float, delta_max: float) -> Arcs:
    """Y u -Y for a distance reading d~: Y = [max(phi~ - phi_max, 0), min(phi~ + phi_max, phi_v)]
    (eqs. (4)-(5)); a local stand-in for the estimator's own, written elsewhere."""
    phi = 2 * math.asin(d_meas / (2 * R))
    phi_max = 2 * math.asin((R_V + delta_max) / (2 * R)) - PHI_V
    y = Arcs.of((max(phi - phi_max, 0.0), min(phi + phi_max, PHI_V)))
    return y | -y


@SETTINGS
@given(
    st.floats(0.05, R_V),
    st.floats(0.0, 0.4),
    st.floats(-1.0, 1.0),
    st.booleans(),
)
def test_reading_set_contains_the_true_phase(d, delta_max, frac, negative):
    """A reading d~ = d + delta, |delta| <= delta_max, of the chord d = 2 R sin(|xi|/2) of a true
    phase |xi| <= phi_v gives a set Y u -Y holding xi. phi_max bounds the error of 2 asin(d/2R)
    where asin is steepest (d = r_v); asin is convex, so the bound holds for every d <= r_v."""
    delta = frac * delta_max
    assume(0.0 <= d + delta <= 2 * R)
    xi = 2 * math.asin(d / (2 * R)) * (-1 if negative else 1)
    assert abs(xi) <= PHI_V
    assert reading_set(d + delta, delta_max).contains(xi), (d, delta, delta_max)
