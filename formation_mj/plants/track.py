"""Robots on a taped circle (seed 003): the paper's own model, (1) with the measurement model (3),
and the sonar robots in MuJoCo (``plants/sonar.py``); the builder of either.

A command is (N,) phase moves u_i [rad], one per iteration of p steps: robot i moves u_i in the
iteration's first step and pauses for the other p - 1 (1). An observation is a
``TrackObservation``: the proximity distances each robot's sonar measured at the pause, behind and
ahead, and the truth the claims need.
"""

import numpy as np

from formation_mj.errors import ConfigError, DivergenceError
from formation_mj.observations import TrackObservation
from formation_mj.plants.ring import LIGHT_SENSORS, faulty, neighbours

BATCHED = True  # this team's plants hold R runs (see plants.team)


def initial_state(robots, rngs: dict[str, np.random.Generator]) -> np.ndarray:
    """(N,) initial phases [rad]: robot 1, the leader, at a uniform phase; each next robot a gap
    drawn uniformly from ``track.spacing_range()`` ahead of the one before (§3.2-3.3), counter-
    clockwise. From the ``initial_poses`` stream."""
    track, rng = robots.track, rngs["initial_poses"]
    low, high = track.spacing_range()
    leader = rng.uniform(0.0, 2 * np.pi)
    gaps = rng.uniform(low, high, track.count - 1)
    return leader + np.concatenate([[0.0], np.cumsum(gaps)])


class IdealTrack:
    """The paper's model: theta_i(kp + 1) = theta_i(kp) + u_i(kp), then p - 1 steps at rest (1);
    at each pause robot i measures the nearest robot behind and ahead, d~ = d + delta with
    |delta| <= delta_max uniform, n.a. beyond r_v (3). A sonar sees the nearest body each way, so
    a robot farther along is hidden behind it (for N = 3 this is (3) itself).

    R runs at once (arrays (R, N, ...)); each run its own track table and sensor stream."""

    name = "ideal"
    max_acceleration = float("inf")
    max_speed = float("inf")
    limited = False
    disturbances = None

    def __init__(self, tracks: list, phases: np.ndarray, period: float,
                 rngs: list[np.random.Generator]) -> None:  # fmt: skip
        self.tracks, self.rngs, self.period = tracks, rngs, period
        self.theta = np.array(phases, dtype=float)  # (R, N)
        self.u = np.zeros(self.theta.shape)
        self.moved = np.zeros(self.theta.shape)
        self.iteration, self.time, self.physics_steps = 0, 0.0, 0
        self.alive = np.ones(len(self.theta), dtype=bool)
        self._radius = np.array([t.radius for t in tracks])[:, None, None]
        self._measure()

    @property
    def n(self) -> int:
        """Number of robots of a run."""
        return self.theta.shape[1]

    @property
    def runs(self) -> int:
        """Number of runs."""
        return len(self.theta)

    @property
    def track(self):
        """The first run's track."""
        return self.tracks[0]

    @property
    def timestep(self) -> float:
        """One iteration is one update of (1) [s]."""
        return self.period

    def _present(self) -> np.ndarray:
        return ~np.array([faulty(t.leaves, self.n, self.iteration) for t in self.tracks])

    def _measure(self) -> None:
        """The pause's readings (3) and the clearances, at the current phases."""
        present = self._present()
        index, gaps = neighbours(self.theta, present)
        distance = 2 * self._radius * np.abs(np.sin(np.where(np.isfinite(gaps), gaps, 0.0) / 2))
        noise = np.array([t.sonar.noise for t in self.tracks])
        reach = np.array([t.sonar.range for t in self.tracks])[:, None, None]
        delta = np.stack([  # drawn every pause, each run from its own stream
            rng.uniform(-x, x, (self.n, 2)) for rng, x in zip(self.rngs, noise, strict=True)
        ])  # fmt: skip
        seen = (index >= 0) & (distance <= reach) & present[..., None]
        self.readings = np.where(seen, distance + delta, np.nan)
        near = np.where(index >= 0, distance, np.inf).min(axis=-1)
        self.clearance = np.where(present & np.isfinite(near), near, np.nan)

    def observe(self) -> TrackObservation:
        """The last pause's readings and the phases now, (R, N, ...) each."""
        shape = self.theta.shape
        nan = np.full(shape, np.nan)  # no line to follow: the model moves along the circle
        positions = self._radius * np.stack([np.cos(self.theta), np.sin(self.theta)], -1)
        return TrackObservation(
            readings=self.readings.copy(),
            phases=self.theta.copy(),
            positions=positions,
            false=np.zeros((*shape, 2), dtype=bool),
            moved=self.moved.copy(),
            lateral=nan,
            wobble=nan.copy(),
            clearance=self.clearance.copy(),
            # the paper's model has no light sensors and no servo: none
            lights=np.full((*shape, LIGHT_SENSORS, 3), np.nan),
            beams=np.full((*shape, 2 * self.track.sonar.positions, 4), np.nan),
        )

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """Hold (R, N) phase moves for the next go; stalled and departed robots do not move."""
        stalls = np.array([faulty(t.stalls, self.n, self.iteration) for t in self.tracks])
        still = stalls | ~self._present()
        self.u = np.where(still, 0.0, np.asarray(u, dtype=float))
        return np.ones(self.theta.shape)

    def advance(self) -> dict[int, DivergenceError]:
        """One iteration of (1): the go, then the pause's measurement (3); returns the runs whose
        phases turned non-finite."""
        start = self.theta.copy()
        self.theta += self.u
        failed = {}
        for r in np.flatnonzero(self.alive & ~np.isfinite(self.theta).all(axis=1)):
            bad = int(np.flatnonzero(~np.isfinite(self.theta[r]))[0])
            failed[int(r)] = DivergenceError(
                f"ideal plant diverged at iteration {self.iteration}, t = {self.time:.1f} s, "
                f"robot R{bad + 1}: non-finite phase"
            )
            self.alive[r] = False
        self.moved = self.theta - start
        self.iteration += 1
        self.time += self.period
        self.physics_steps += 1
        self._measure()
        return failed


def build(robots: list, plant: str, period: float, period_key: str, phases: list, command: str,
          rngs: list[dict], threads: int = 1):  # fmt: skip
    """The named plant holding R runs, run r's team at ``phases[r]``: ``ideal`` (the paper's
    model) or ``mujoco`` (the sonar robots on the taped circle). ``command`` must be ``phase``.

    Raises:
        ConfigError: the law does not command phase moves, or the scene cannot be built.
        ValueError: the runs differ in what their plant's model is made of (team, radius).
    """
    if command != "phase":
        raise ConfigError("robots.track", f"robots on a track take phase moves, not {command}")
    tracks, streams = [r.track for r in robots], [g["sensors"] for g in rngs]
    state = np.stack([np.asarray(p, dtype=float) for p in phases])
    if plant == "ideal":
        return IdealTrack(tracks, state, period, streams)
    from formation_mj.plants.sonar import MujocoSonarTeam  # MuJoCo and dm_control: imported here

    try:
        return MujocoSonarTeam(tracks, state, period, streams, threads)
    except ConfigError:  # names its own key
        raise
    except ValueError as exc:  # the compiler, or runs of two tracks
        if "a batch of sonar runs" in str(exc):
            raise
        first = str(exc).strip().splitlines()[0]
        raise ConfigError(period_key, f"cannot build the track scene: {first}") from None
