"""Closed arcs of the circle S^1: the interval arithmetic of seed 003's estimator.

Seed 003 keeps, for each robot i and each other robot j, a multi-interval estimate Gamma_ij of the
relative phase xi_ij = rem(theta_i - theta_j) in [-pi, pi). The estimator intersects it with the
sets a sonar reading allows (eqs. (4)-(5): a reading Y gives Y u -Y, since its sign is unknown),
shifts it by the input interval for the prediction Gamma + u_hat (eqs. (9)-(10)), takes its hull
H_ij and counts its intervals (the lambda of Algorithm 2). ``Arcs`` is that set type: a finite
union of closed arcs, immutable, in plain floats.

Representation: ``pieces`` are closed intervals (lo, hi) of [-pi, pi], sorted, pairwise disjoint
and non-touching; an arc across the seam +-pi is stored as [lo, pi] and [-pi, hi], and pi and -pi
are the same point. The form is canonical (one set, one ``pieces``), so ``==`` compares sets:

* a point at the seam is stored as (-pi, -pi), never (pi, pi), and is dropped when a piece
  already ends at pi (it is that piece's end);
* pieces that overlap or touch exactly merge; there is no tolerance in the set operations, so
  two arcs a rounding error apart stay two arcs (``contains`` takes an explicit ``tol``).

Wrapping is exact: ``rem`` is ``math.remainder`` by the float 2 pi, with +pi sent to -pi, so a
value and its mirror wrap consistently at the seam.
"""

import math
from dataclasses import dataclass

PI = math.pi
TAU = math.tau  # == 2 * PI exactly in binary floating point

Piece = tuple[float, float]


def rem(x: float) -> float:
    """rem(x) in [-pi, pi): x minus the nearest multiple of 2 pi, computed exactly."""
    r = math.remainder(x, TAU)  # exact, in [-pi, pi]; ties (|r| == pi) may land on +pi
    return -PI if r >= PI else r


wrap = rem  # the one wrapping helper; both names are public


def _check(lo: float, hi: float) -> None:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"arc bounds must be finite, got ({lo!r}, {hi!r})")
    if lo > hi:
        raise ValueError(f"arc needs lo <= hi, got ({lo!r}, {hi!r})")


def _pair(lo: float, hi: float) -> list[Piece] | None:
    """The arc [lo, hi] (real, lo <= hi) as pieces of [-pi, pi]; None for the whole circle.

    Both ends are wrapped by the exact rem, so a pair already in [-pi, pi] is kept bit for bit.
    For a length hi - lo < 2 pi the arc crosses the seam exactly when rem(hi) < rem(lo) (an end
    at pi itself wraps to -pi and gives a seam point that _canonical absorbs).
    """
    if hi - lo >= TAU:
        return None
    wlo, whi = rem(lo), rem(hi)
    if whi >= wlo:
        return [(wlo, whi)]
    return [(wlo, PI), (-PI, whi)]


def _canonical(pieces) -> tuple[Piece, ...]:
    """Sort and merge pieces of [-pi, pi] into the canonical form described in the module."""
    # (pi, pi) is the seam point; store it as (-pi, -pi). `+ 0.0` turns -0.0 into 0.0 for repr.
    raw = sorted((-PI, -PI) if lo == PI else (lo + 0.0, hi + 0.0) for lo, hi in pieces)
    out: list[list[float]] = []
    for lo, hi in raw:
        if out and lo <= out[-1][1]:  # overlapping or touching exactly: one piece
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    if len(out) >= 2 and out[0] == [-PI, -PI] and out[-1][1] == PI:
        out.pop(0)  # the seam point is already the end of the last piece
    return tuple((lo, hi) for lo, hi in out)


@dataclass(frozen=True, slots=True)
class Arcs:
    """A finite union of closed arcs of S^1, in the canonical form of the module docstring.

    Build it with ``Arcs.of``, ``Arcs.empty`` or ``Arcs.full``; the constructor accepts only
    ``pieces`` already canonical (and raises ValueError otherwise).

    Attributes:
        pieces: sorted, disjoint, non-touching closed intervals (lo, hi) of [-pi, pi] [rad].
    """

    pieces: tuple[Piece, ...] = ()

    def __post_init__(self) -> None:
        pieces = tuple(self.pieces)
        for p in pieces:
            if len(p) != 2:
                raise ValueError(f"a piece is a pair (lo, hi), got {p!r}")
            _check(*p)
            if p[0] < -PI or p[1] > PI:
                raise ValueError(f"a piece lies in [-pi, pi], got {p!r}; use Arcs.of to wrap")
        canon = _canonical(pieces)
        if canon != pieces:
            raise ValueError(f"pieces not canonical: {pieces!r}; Arcs.of gives {canon!r}")
        object.__setattr__(self, "pieces", canon)  # floats, with -0.0 as 0.0

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def empty(cls) -> "Arcs":
        """The empty set."""
        return cls(())

    @classmethod
    def full(cls) -> "Arcs":
        """The whole circle, stored as the single piece (-pi, pi)."""
        return cls(((-PI, PI),))

    @classmethod
    def of(cls, *pairs: tuple[float, float]) -> "Arcs":
        """The union of arcs [lo, hi] for any real lo <= hi, wrapped onto the circle.

        A pair with hi - lo >= 2 pi is the whole circle; overlapping or touching arcs merge.
        Raises ValueError for lo > hi or a non-finite bound.
        """
        pieces: list[Piece] = []
        for pair in pairs:
            lo, hi = (float(v) for v in pair)
            _check(lo, hi)
            ps = _pair(lo, hi)
            if ps is None:
                return cls.full()
            pieces += ps
        return cls(_canonical(pieces))

    # -- set operations -----------------------------------------------------------------------

    def _saturated(self) -> list[Piece]:
        """pieces, plus the seam as both (-pi, -pi) and (pi, pi) when it belongs to the set.

        Intersecting in the linear coordinate of [-pi, pi] would miss the seam point where one
        set holds it as pi and the other as -pi; listing it at both ends makes that exact.
        """
        ps = list(self.pieces)
        if ps and (ps[0][0] == -PI or ps[-1][1] == PI):
            ps += [(-PI, -PI), (PI, PI)]
        return ps

    def __and__(self, other: "Arcs") -> "Arcs":
        if not isinstance(other, Arcs):
            return NotImplemented
        out = []
        for alo, ahi in self._saturated():
            for blo, bhi in other._saturated():
                lo, hi = max(alo, blo), min(ahi, bhi)
                if lo <= hi:
                    out.append((lo, hi))
        return Arcs(_canonical(out))

    def __or__(self, other: "Arcs") -> "Arcs":
        if not isinstance(other, Arcs):
            return NotImplemented
        return Arcs(_canonical(self.pieces + other.pieces))

    def __neg__(self) -> "Arcs":
        """The mirror image {-x : x in self} (a reading's sign is unknown: Y u -Y)."""
        return Arcs(_canonical((-hi, -lo) for lo, hi in self.pieces))

    def _arcs(self) -> list[Piece]:
        """The maximal arcs as unwrapped (start, end), start in [-pi, pi], end - start <= 2 pi.

        An arc across the seam (pieces [lo, pi] and [-pi, hi]) is one arc (lo, hi + 2 pi).
        """
        ps = self.pieces
        if self.count < len(ps):
            return [(ps[-1][0], ps[0][1] + TAU), *ps[1:-1]]
        return list(ps)

    def shift(self, lo: float, hi: float) -> "Arcs":
        """The Minkowski sum {x + y : x in self, y in [lo, hi]}, wrapped (the prediction
        Gamma + u_hat of eqs. (9)-(10)); the whole circle once an arc would cover it.

        Each maximal arc is moved as one pair, so an arc across the seam stays one arc (moving
        its two pieces apart would round their shared end at the seam two ways).
        """
        lo, hi = float(lo), float(hi)
        _check(lo, hi)
        pieces: list[Piece] = []
        for start, end in self._arcs():
            ps = _pair(start + lo, end + hi)
            if ps is None:
                return Arcs.full()
            pieces += ps
        return Arcs(_canonical(pieces))

    # -- measures and queries -----------------------------------------------------------------

    @property
    def width(self) -> float:
        """Total length (measure) [rad]: 2 pi for the full circle, 0 for the empty set."""
        return sum(hi - lo for lo, hi in self.pieces)

    @property
    def count(self) -> int:
        """Number of maximal arcs on the circle (Algorithm 2's lambda): a piece ending at pi and
        one starting at -pi are one arc; the full circle counts 1, the empty set 0."""
        n = len(self.pieces)
        if n >= 2 and self.pieces[0][0] == -PI and self.pieces[-1][1] == PI:
            return n - 1
        return n

    @property
    def is_empty(self) -> bool:
        """Whether the set is empty."""
        return not self.pieces

    def __bool__(self) -> bool:
        return bool(self.pieces)

    def contains(self, x: float, tol: float = 0.0) -> bool:
        """Whether angle x (any real, wrapped by rem) lies in the set, or within tol of it along
        the circle. With tol = 0 the test is exact."""
        w = rem(x)
        for lo, hi in self.pieces:
            if lo <= w <= hi or (w == -PI and hi == PI):
                return True
            if tol > 0 and min(abs(rem(w - lo)), abs(rem(w - hi))) <= tol:
                return True
        return False

    def hull(self) -> tuple[float, float] | None:
        """The linear hull (inf H, sup H) of the pieces in [-pi, pi] (the paper's H_ij), or None
        for the empty set."""
        if not self.pieces:
            return None
        return self.pieces[0][0], self.pieces[-1][1]

    def nearest(self) -> float:
        """The least |x| over x in the set: the smallest phase distance it allows (0 if it holds
        0, inf if it is empty)."""
        best = math.inf
        for lo, hi in self.pieces:
            if lo <= 0.0 <= hi:
                return 0.0
            best = min(best, abs(lo), abs(hi))
        return best

    def __repr__(self) -> str:
        if not self.pieces:
            return "Arcs.empty()"
        if self.pieces == ((-PI, PI),):
            return "Arcs.full()"
        return "Arcs.of(" + ", ".join(f"({lo!r}, {hi!r})" for lo, hi in self.pieces) + ")"
