"""The toy paper as a PaperKind, with its [law] table; its law runs over a run axis or not."""

from typing import Literal

import numpy as np

from formation_mj.errors import ConfigError
from formation_mj.kinds import PaperKind
from formation_mj.schema import LawConfig, Positive, Vec2, WeightedEdge, check_edges

from . import law, metrics


class ConsensusConfig(LawConfig):
    """gain: k [1/s]; offsets: c_i [m]; edges: a_ij."""

    kind: Literal["consensus"]
    gain: Positive
    offsets: tuple[Vec2, ...]
    edges: tuple[WeightedEdge, ...]

    def check(self, robots, run) -> None:
        if len(self.offsets) != robots.n:
            raise ConfigError("law.offsets", f"{len(self.offsets)} offsets for N = {robots.n}")
        check_edges(self.edges, robots.n)


def build(config, robots, period, rng):
    a = np.zeros((robots.n, robots.n))
    for e in config.edges:
        a[e.to - 1, e.source - 1] = e.w
    return law.Consensus(a, np.array(config.offsets), config.gain)


KIND = PaperKind(
    name="consensus",
    config=ConsensusConfig,
    build=build,
    signals=metrics.signals,
    metrics=(metrics.final,),
    constants=("rate",),
    points="positions",
)
