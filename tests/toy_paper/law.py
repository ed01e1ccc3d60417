"""A toy fourth paper: displacement-based consensus of single integrators, u_i = -k sum_j a_ij
((p_i - c_i) - (p_j - c_j)), so that every robot reaches its place c_i about a common point."""

import numpy as np

from formation_mj.kinds import Law
from formation_mj.observations import PointObservation


class Consensus(Law):
    """The law over the team, vectorised over robots, and over runs where batched (the same
    arithmetic over a leading run axis)."""

    command = "velocity"

    def __init__(self, adjacency: np.ndarray, offsets: np.ndarray, gain: float) -> None:
        self.laplacian = np.diag(adjacency.sum(axis=1)) - adjacency
        self.offsets, self.gain, self.runs = offsets, gain, 1
        # the slowest mode of the closed loop p' = -k L p: its rate k lambda_2
        self.constants = {"rate": gain * float(np.sort(np.linalg.eigvals(self.laplacian).real)[1])}

    @classmethod
    def stack(cls, laws: "list[Consensus]") -> "Consensus":
        """Runs of one graph, each its own gain."""
        first = laws[0]
        for law in laws:
            if not np.array_equal(law.laplacian, first.laplacian):
                raise ValueError("the toy batches runs of one graph only")
        law = cls.__new__(cls)
        law.__dict__.update(first.__dict__)
        law.gain = np.array([lw.gain for lw in laws])[:, None, None]  # (R, 1, 1)
        law.runs = len(laws)
        return law

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        e = obs.positions - self.offsets
        u = -self.gain * np.einsum("ij,...jk->...ik", self.laplacian, e)
        return u, {"place_error": np.sqrt(((e - e.mean(axis=-2, keepdims=True)) ** 2).sum(-1))}

    def summaries(self) -> list[dict]:
        return [{} for _ in range(self.runs)]
