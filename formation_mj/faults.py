"""A scenario's robot faults between the plant and the law, for R runs: a stopped robot's commands
are zero, a faulty sensor's reading of its position is off. The law is never edited, and the
recording keeps the truth; message faults (loss, delay, links down, silent robots) are the
network's (:meth:`formation_mj.network.Network.configure`)."""

import dataclasses

import numpy as np

from formation_mj.observations import PointObservation, PoseObservation
from formation_mj.schema import Faults


class Injector:
    """The robot faults of R runs, at the sampling period h [s].

    Args:
        faults: each run's ``[faults]``.
        period: control period h [s].
        rngs: each run's ``faults`` stream of the seed tree (sensor noise).
    """

    def __init__(
        self, faults: list[Faults], period: float, rngs: list[np.random.Generator]
    ) -> None:
        self.h, self.rngs = period, rngs
        self.stopped = [
            (r, f) for r, fs in enumerate(faults) for f in fs.robots if f.fault == "stopped"
        ]
        self.sensors = [
            (r, f) for r, fs in enumerate(faults) for f in fs.robots if f.fault == "sensor"
        ]

    @staticmethod
    def _on(fault, t: float) -> bool:
        return fault.start <= t + 1e-12 < fault.end

    def sense(self, t: float, obs: PointObservation | PoseObservation):
        """What the laws read at t: the observation (R, N, ...) with each faulty sensor's position
        offset by its bias plus noise (every field holding that position: a point, or an axle's
        x, y), the noise drawn from its own run's stream in the order of the run's faults."""
        active = [(r, f) for r, f in self.sensors if self._on(f, t)]
        if not active:
            return obs
        changes = {}
        for name in ("positions", "poses"):
            if getattr(obs, name, None) is not None:
                changes[name] = getattr(obs, name).copy()
        for r, f in active:
            offset = np.array(f.bias) + (self.rngs[r].normal(0.0, f.noise, 2) if f.noise else 0.0)
            for array in changes.values():
                array[r, f.robot - 1, :2] += offset
        return dataclasses.replace(obs, **changes)

    def command(self, t: float, command: np.ndarray) -> np.ndarray:
        """The commands (R, N, ...) the plant gets at t: zero for each stopped robot."""
        active = [(r, f) for r, f in self.stopped if self._on(f, t)]
        if not active:
            return command
        command = np.array(command, dtype=float)
        for r, f in active:
            command[r, f.robot - 1] = 0.0
        return command
