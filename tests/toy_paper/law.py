"""A toy fourth paper: displacement-based consensus of single integrators, u_i = -k sum_j a_ij
((p_i - c_i) - (p_j - c_j)), so that every robot reaches its place c_i about a common point."""

import numpy as np

from formation_mj.kinds import Law
from formation_mj.observations import PointObservation


class Consensus(Law):
    """The law over the team, vectorised over robots."""

    command = "velocity"

    def __init__(self, adjacency: np.ndarray, offsets: np.ndarray, gain: float) -> None:
        self.laplacian = np.diag(adjacency.sum(axis=1)) - adjacency
        self.offsets, self.gain = offsets, gain
        # the slowest mode of the closed loop p' = -k L p: its rate k lambda_2
        self.constants = {"rate": gain * float(np.sort(np.linalg.eigvals(self.laplacian).real)[1])}

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        e = obs.positions - self.offsets
        u = -self.gain * self.laplacian @ e
        return u, {"place_error": np.linalg.norm(e - e.mean(axis=0), axis=1)}
