"""Seed 003's law: the leader's (7a), the followers' three-level (7b), and each follower's interval
estimate of its pursuant's relative phase, (4)-(6) and (8)-(10), once per iteration of p steps.

Robot i keeps, for every other robot j, a multi-interval estimate Gamma_ij of xi_ij =
rem(theta_i - theta_j) on the circle (``arcs.Arcs``). At each pause it intersects the prediction
with what its sonar says (9), tests whether it knows its closest pursuant (6), moves by (7b), and
predicts the estimate one iteration ahead with the input interval (8) (10).

Choices where the paper is silent (also in the scenario files' notes):

- Which reading is of which robot. The sonar reads the nearest body behind and the nearest ahead;
  the reading behind is taken as one of robot i - 1 (the robot behind in the team's order) and the
  one ahead of robot i + 1, and every other robot is "n.a." for robot i. The estimator still uses
  Y u -Y (the sign of a distance is unknown), as (9) says: the direction only tells which estimate
  a reading updates.
- An estimate that becomes empty (a false reading, a miss, a reading out of the noise bound, a
  pursuant that did not move as (8) assumed): the reading is rejected and the prediction kept
  (``rejected``), up to ``rejections`` times in a row; then robot i forgets what it knew and starts
  again from (9) with k_i unset (it stops, (7b)'s "otherwise"), counted in ``resets``.
- H of (6)-(7): the hull of Gamma in [-pi, pi]; Gamma_1^ij's infimum in (6) is the least phase
  distance |xi| Gamma_ij allows (``Arcs.nearest``).

NumPy and the standard library only.
"""

import math

import numpy as np

from formation_mj.kinds import EachRun, Law
from formation_mj.observations import TrackObservation
from formation_mj.papers.pausego.arcs import Arcs

# Pieces of an estimate kept in the recording (an estimate has two or three in practice).
PIECES = 8


def phase_distance(d: float, radius: float) -> float:
    """phi~ = 2 arcsin(d / 2R) (below (5)): the phase gap a chord d spans [rad]."""
    return 2 * math.asin(min(d / (2 * radius), 1.0))


def uncertainty(radius: float, reach: float, noise: float) -> float:
    """phi_max = 2 arcsin((r_v + delta_max) / 2R) - 2 arcsin(r_v / 2R) (below (5)) [rad]."""
    return phase_distance(reach + noise, radius) - phase_distance(reach, radius)


def keep(row: np.ndarray, arcs: Arcs) -> None:
    """Write an estimate's pieces into a (PIECES, 2) NaN-padded row of the recording."""
    if arcs.pieces:
        row[: min(len(arcs.pieces), PIECES)] = arcs.pieces[:PIECES]


class PauseAndGo(Law):
    """Laws (7a)-(7b) with the estimator (8)-(10), for robots 1 (the leader) to N.

    Args:
        n: number of robots N.
        omega_ref, c: the gains of (7) [rad per step].
        radius: R [m]; reach: r_v [m]; noise: delta_max [m]; body: a shell's diameter [m].
        leaves: (robot index from 0, iteration) of each robot that leaves (Remark 2): from that
            iteration the others aim at 2 pi / (N - N_r).
        collision_stop: the hardware's safety layer of §3.2 (``config.PauseAndGoConfig``).
        rejections: contradicting readings in a row an estimate rejects before it starts over.
    """

    command = "phase"

    def __init__(self, n: int, omega_ref: float, c: float, radius: float, reach: float,
                 noise: float, body: float, leaves: tuple[tuple[int, int], ...] = (),
                 collision_stop: bool = True, rejections: int = 1) -> None:  # fmt: skip
        self.n, self.omega_ref, self.c = n, omega_ref, c
        self.radius, self.noise, self.body = radius, noise, body
        self.leaves, self.collision_stop, self.rejections = leaves, collision_stop, rejections
        self.phi_v = phase_distance(reach, radius)  # visibility cone, (i) of §2.1
        self.phi_max = uncertainty(radius, reach, noise)  # below (5)
        beyond = Arcs.of((self.phi_v, math.pi))  # I-bar = (phi_v, pi] of (4)
        self.unseen = beyond | -beyond
        # Gamma_ij(kp | (k-1)p), from Gamma_ij(0 | -p) = [-pi, pi) (9)
        self.prior = [[Arcs.full() for _ in range(n)] for _ in range(n)]
        self.k_i = np.full(n, -1)  # iteration at which (6) first held; -1: not yet
        self.resets = np.zeros(n, dtype=int)
        self.rejected = np.zeros(n, dtype=int)
        self.streak = np.zeros((n, n), dtype=int)  # contradicting readings in a row, per (i, j)
        self.iteration = 0
        self.constants = {"phi_v": self.phi_v, "phi_max": self.phi_max}

    @classmethod
    def stack(cls, laws: "list[PauseAndGo]") -> EachRun:
        """R runs of the law: each keeps its own estimates (sets of arcs, not arrays)."""
        return EachRun(laws)

    def measured(self, d: float) -> Arcs:
        """Y_ij u -Y_ij of (5) for a reading d~ [m]: the relative phases it allows."""
        phi = phase_distance(d, self.radius)
        low, high = max(phi - self.phi_max, 0.0), min(phi + self.phi_max, self.phi_v)
        if low > high:  # a reading beyond r_v + delta_max: no phase within the cone fits it
            return Arcs.empty()
        y = Arcs.of((low, high))
        return y | -y

    def step(self, t: float, obs: TrackObservation) -> tuple[np.ndarray, dict]:
        n, k = self.n, self.iteration
        gone = {i for i, at in self.leaves if k >= at}
        present = [i for i in range(n) if i not in gone]
        spacing = 2 * math.pi / len(present)  # told 2 pi / (N - N_r) (Remark 2)
        order = {i: m for m, i in enumerate(present)}
        u = np.zeros(n)
        estimate = np.full(n, np.nan)
        pieces = np.full((n, PIECES, 2), np.nan)
        predicted = np.full((n, PIECES, 2), np.nan)
        count, width = np.zeros(n, dtype=int), np.full(n, np.nan)
        held = np.zeros(n, dtype=bool)
        pursuant = np.full(n, -1)
        for i in present:
            m = order[i]
            behind, ahead = present[m - 1], present[(m + 1) % len(present)]
            if i == 0:
                u[i] = self.omega_ref  # (7a)
            else:
                pursuant[i] = behind
                readings = {behind: obs.readings[i, 0], ahead: obs.readings[i, 1]}
                before = self.prior[i][behind]  # Gamma_{i,i-1}(kp | (k-1)p), from (10)
                keep(predicted[i], before)
                gamma = self._update(i, behind, readings, present)
                g = gamma[behind]
                if self.k_i[i] < 0 and self._identifies(g, gamma, behind, present, i):
                    self.k_i[i] = k  # (6) holds for the first time: k_i
                if self.k_i[i] >= 0:
                    estimate[i] = g.hull()[1]  # Theta-hat = sup H(kp | kp)
                    u[i] = self.omega_ref + self.c * (estimate[i] < spacing)  # (7b)
                keep(pieces[i], g)
                count[i], width[i] = g.count, g.width
            front = obs.readings[i, 1]
            if self.collision_stop and front - self.noise - self.radius * u[i] < self.body:
                u[i], held[i] = 0.0, True  # §3.2: the sonar ahead stops a move into a body
            if i != 0:
                self._predict(i, u[i], behind, readings, present, gamma)
        self.iteration += 1
        return u, {
            "estimate": estimate,
            "identified": self.k_i >= 0,
            "pursuit": pieces,
            "predicted": predicted,
            "intervals": count,
            "width": width,
            "held": held,
            "resets": self.resets.copy(),
            "rejected": self.rejected.copy(),
            "pursuant": pursuant,
            "spacing": np.full(n, spacing),
        }

    def _update(self, i: int, behind: int, readings: dict, present: list[int]) -> dict:
        """Gamma_ij(kp | kp) for every j != i by (9). Where the sonar contradicts an estimate (the
        intersection is empty), the reading is rejected and the prediction kept, up to
        ``rejections`` times in a row; then robot i starts over from what it reads."""
        identified = self.k_i[i] >= 0
        gamma = {}
        for j in present:
            if j == i:
                continue
            d = readings.get(j, math.nan)
            seen = not math.isnan(d)
            prior = self.prior[i][j]
            if identified and j != behind:
                gamma[j] = Arcs.empty()  # (9), first case
                continue
            if identified and not seen:
                g = prior & self.unseen  # (9), second case
            elif not seen:
                g = self.unseen  # (9), third case: no intersection before k_i
            else:
                g = prior & self.measured(d)  # (9), otherwise
            if g.is_empty and self.streak[i, j] < self.rejections:
                self.streak[i, j] += 1  # a false reading, a miss, or a robot not as (8) says
                self.rejected[i] += 1
                g = prior
            elif not g.is_empty:
                self.streak[i, j] = 0
            gamma[j] = g
        if gamma[behind].is_empty or any(g.is_empty for j, g in gamma.items() if not identified):
            self.streak[i] = 0  # the readings contradict what robot i knew: start over
            self.k_i[i] = -1
            self.resets[i] += 1
            for j in gamma:
                d = readings.get(j, math.nan)
                gamma[j] = self.unseen if math.isnan(d) else self.measured(d)
        return gamma

    def _identifies(self, g: Arcs, gamma: dict, behind: int, present: list, i: int) -> bool:
        """(6): inf H_{i,i-1} > 0 and sup H_{i,i-1} below every other robot's least distance."""
        hull = g.hull()
        if hull is None or hull[0] <= 0:
            return False
        return all(hull[1] < gamma[j].nearest() for j in present if j not in (i, behind))

    def _predict(self, i: int, u_i: float, behind: int, readings: dict, present: list,
                 gamma: dict) -> None:  # fmt: skip
        """Gamma_ij((k+1)p | kp) = Gamma_ij(kp | kp) + u_i - u-hat_j^i (10), with (8)."""
        top = self.omega_ref + self.c
        for j, g in gamma.items():
            if self.k_i[i] >= 0 and j == behind:
                seen = not math.isnan(readings.get(j, math.nan))
                low, high = (self.omega_ref, top) if seen else (self.omega_ref,) * 2  # (8)
            else:
                low, high = 0.0, top  # (8), otherwise
            self.prior[i][j] = g.shift(u_i - high, u_i - low)

    def summary(self) -> dict:
        """k_i of every follower (iterations; -1 where (6) never held), resets and rejections."""
        return {
            "k_i": [int(k) for k in self.k_i[1:]],
            "resets": [int(r) for r in self.resets[1:]],
            "rejected": [int(r) for r in self.rejected[1:]],
        }
