"""The example law: displacement consensus of the controlled points, pinned to a leader,

    u_i = -k [sum_j a_ij ((p_i - c_i) - (p_j - c_j)) + b_i ((p_i - c_i) - p_0(t))],

so that every robot reaches its place c_i about a common point (p_0(t), where pinned robots hear a
leader). No leader velocity is fed forward: a moving leader is followed with a lag. Over arrays
with a leading run axis: R runs of one graph are one call per period."""

import numpy as np

from formation_mj.kinds import Law
from formation_mj.observations import PointObservation


class Consensus(Law):
    """The law of R runs (built for one; ``stack`` joins runs of one graph, each its own gain)."""

    command = "velocity"  # planar velocities of the controlled points [m/s]

    def __init__(self, adjacency: np.ndarray, offsets: np.ndarray, gain: float,
                 pins: np.ndarray | None = None, leader=None) -> None:  # fmt: skip
        self.laplacian = np.diag(adjacency.sum(axis=1)) - adjacency
        self.offsets = offsets
        self.pins = np.zeros(len(offsets)) if pins is None else pins  # b_i
        self.leader = leader  # p_0(t) -> (p, dp, ddp), or None
        self.gain = np.array([[[gain]]])  # (R, 1, 1)
        # the slowest mode of p' = -k (L + B) p: its rate k min Re eig, or k lambda_2 unpinned
        rates = np.sort(np.linalg.eigvals(self.laplacian + np.diag(self.pins)).real)
        self.constants = {"rate": gain * float(rates[0] if self.pins.any() else rates[1])}

    @classmethod
    def stack(cls, laws: "list[Consensus]") -> "Consensus":
        """One law over the runs of ``laws`` (one graph, offsets and leader), in their order."""
        first = laws[0]
        for law in laws:
            if not (np.array_equal(law.laplacian, first.laplacian)
                    and np.array_equal(law.offsets, first.offsets)
                    and np.array_equal(law.pins, first.pins) and law.leader == first.leader):  # fmt: skip
                raise ValueError("a batch needs one graph, one set of offsets and one leader")
        law = cls.__new__(cls)
        law.__dict__.update(first.__dict__)
        law.gain = np.concatenate([lw.gain for lw in laws])
        return law

    def step(self, t: float, obs: PointObservation) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(R, N, 2) commands and the signal ``place_error`` (R, N) [m]."""
        e = obs.positions - self.offsets  # (R, N, 2)
        pull = np.einsum("ij,rjk->rik", self.laplacian, e)
        if self.leader is not None:
            pull += self.pins[:, None] * (e - self.leader(t)[0])
        u = -self.gain * pull
        spread = e - e.mean(axis=1, keepdims=True)
        return u, {"place_error": np.sqrt((spread**2).sum(-1))}

    def summaries(self) -> list[dict]:
        """Each run's counts: none."""
        return [{} for _ in range(len(self.gain))]
