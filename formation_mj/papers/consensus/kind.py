"""The example law as a formation-mj paper: what the benchmark needs to know of it."""

import numpy as np

from formation_mj.kinds import PaperKind

from . import hypotheses, law, metrics
from .config import Config


def build(config, robots, period, rng):
    """The law of one run, from its ``[law]`` table (1-based robots there, 0-based here)."""
    a = np.zeros((robots.n, robots.n))
    for e in config.edges:
        a[e.to - 1, e.source - 1] = e.w
    pins = np.zeros(robots.n)
    pins[[p - 1 for p in config.pins]] = 1.0
    leader = config.leader.leader() if config.leader is not None else None
    return law.Consensus(a, np.array(config.offsets), config.gain, pins, leader)


KIND = PaperKind(
    name="consensus",
    config=Config,
    build=build,
    signals=metrics.signals,
    metrics=(metrics.final,),
    constants=("rate",),
    points="positions",
    batched=True,
    hypotheses=hypotheses.check,
)
