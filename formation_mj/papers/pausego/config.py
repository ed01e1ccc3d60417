"""Seed 003's ``[law]`` table: the pause-and-go estimator (4)-(10) and the three-level law (7)."""

import math
from typing import Annotated, ClassVar, Literal

from pydantic import Field, Strict

from formation_mj.errors import ConfigError
from formation_mj.schema import LawConfig, Positive, Robots, Run


class PauseAndGoConfig(LawConfig):
    """Seed 003, (7a)-(7b) with the interval estimator (8)-(10), pause and go as in (1).

    Attributes:
        omega_ref: the leader's move per iteration, u_1 = omega_ref (7a) [rad per step].
        c: a follower's extra move while its pursuant is closer than 2 pi / N (7b) [rad].
        epsilon: the formation error epsilon of (2) [rad] (Proposition 2 needs c < eps/(N-1)).
        p: steps per iteration (1): one step of motion, then p - 1 at rest.
        step: duration of one step [s] (§3.2: 1 s); the control period is p * step.
        collision_stop: the robots' own collision avoidance of §3.2: a robot whose sonar reads
            a body ahead within reach of its next move (the move, a shell and delta_max) stays
            put that iteration. It is the hardware's safety layer, not part of (7).
        rejections: readings in a row that contradict an estimate (an empty intersection in (9))
            that robot i rejects, keeping its prediction, before it starts over (the paper is
            silent on an empty estimate; 0: start over at once).
    """

    team: ClassVar[Literal["track"]] = "track"
    kind: Literal["pausego"]
    omega_ref: Positive
    c: Positive
    epsilon: Positive
    p: Annotated[int, Strict(), Field(ge=1, le=10**6)]
    step: Positive = 1.0
    collision_stop: bool = True
    rejections: Annotated[int, Strict(), Field(ge=0, le=1000)] = 1

    def check(self, robots: Robots, run: Run) -> None:
        """The team has three robots or more; the period is p steps; a move stays under pi."""
        track = robots.track
        if track.count - len({f.robot for f in track.leaves}) < 3:
            key = "robots.track.leaves" if track.leaves else "robots.track.count"
            raise ConfigError(key, "a pursuant and a robot ahead need N >= 3 robots on the track")
        for k, f in enumerate(track.leaves):
            if f.robot == 1:
                raise ConfigError(
                    f"robots.track.leaves.{k}.robot",
                    "the leader cannot leave: the scheme as written elects no other",
                )
        for key, period in run.periods().items():
            if not math.isclose(period, self.p * self.step, rel_tol=1e-9):
                raise ConfigError(
                    key,
                    f"{period:g} s is not one iteration of p = {self.p} steps of {self.step:g} s "
                    f"({self.p * self.step:g} s)",
                )
        if self.omega_ref + self.c >= math.pi:
            raise ConfigError(
                "law.c", "omega_ref + c reaches pi: a move could pass the robot ahead"
            )


CONFIG = PauseAndGoConfig
