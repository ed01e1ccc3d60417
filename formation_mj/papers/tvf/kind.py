"""Seed 001 as a PaperKind: laws (23)-(24) built from the ``[law]`` table, Assumption 2 checked on
the drawn poses."""

import numpy as np

from formation_mj.errors import ConfigError
from formation_mj.geometry import min_front_point_gap
from formation_mj.kinds import PaperKind
from formation_mj.papers.tvf import hypotheses, metrics
from formation_mj.papers.tvf.config import TvfConfig
from formation_mj.papers.tvf.law import TvfLaw, params
from formation_mj.schema import Robots


def build(law: TvfConfig, robots: Robots, period: float, rng: np.random.Generator) -> TvfLaw:
    """Laws (23)-(24) with the parameters of the file (1-based there, 0-based here)."""
    return TvfLaw(params(law, robots.n), period, rng)


def arrange(law: TvfConfig, robots: Robots, poses: np.ndarray, rng: np.random.Generator):
    """The robots as the file names them, once Assumption 2 holds for the poses drawn."""
    if min_front_point_gap(poses, law.front_point) < law.d:
        raise ConfigError(
            "robots.jitter", "this seed's jitter puts two front points closer than d (Assumption 2)"
        )
    return poses


KIND = PaperKind(
    name="tvf",
    config=TvfConfig,
    build=build,
    arrange=arrange,
    signals=metrics.signals,
    metrics=(metrics.tracking,),
    constants=("epsilon", "eta_hat", "norm_A_inv", "eta_m", "eta_c"),
    points="front_points",
    figures="formation_mj.papers.tvf.figures",
    rerun="formation_mj.papers.tvf.rerun",
    report_rows=(
        ("epsilon [1/s], field gain 4 (2 eta_hat / d)", ("epsilon",)),
        ("eta_hat [m/s], Lemma 2 velocity bound", ("eta_hat",)),
        ("||A^-1|| of Lemma 2", ("norm_A_inv",)),
        ("eta_m, eta_c [m/s]", ("eta_m", "eta_c")),
        (
            "largest (v, w) commanded [m/s, rad/s]",
            ("max_command_speed_m_s", "max_command_turn_rate_rad_s"),
        ),
        ("closing speed entering a field [m/s]", ("entry_closing_speed_m_s",)),
        (
            "closest front points at the samples, between them [m]",
            ("min_pair_distance", "min_pair_distance_between_m"),
        ),
        ("no-collision-less-sampling-allowance's allowance [m]", ("entry_allowance_m",)),
        ("time inside a repulsive field [s]", ("field_active_time_s",)),
    ),
    hypotheses=hypotheses.check,
    batched=True,
)
