"""Seed 003 as a PaperKind: the pause-and-go law built from the ``[law]`` and ``[robots.track]``
tables."""

import numpy as np

from formation_mj.kinds import PaperKind
from formation_mj.papers.pausego import hypotheses, metrics
from formation_mj.papers.pausego.config import PauseAndGoConfig
from formation_mj.papers.pausego.law import PauseAndGo
from formation_mj.papers.pausego.report import table1
from formation_mj.schema import Robots


def build(law: PauseAndGoConfig, robots: Robots, period: float, rng: np.random.Generator):
    """Laws (7a)-(7b) with the estimator (8)-(10); the sonar's reach and noise bound are what the
    robots know of their sensor (phi_v, phi_max)."""
    track = robots.track
    return PauseAndGo(
        n=track.count,
        omega_ref=law.omega_ref,
        c=law.c,
        radius=track.radius,
        reach=track.sonar.range,
        noise=track.sonar.noise,
        body=track.body,
        leaves=tuple((f.robot - 1, f.iteration) for f in track.leaves),
        collision_stop=law.collision_stop,
        rejections=law.rejections,
    )


KIND = PaperKind(
    name="pausego",
    config=PauseAndGoConfig,
    build=build,
    signals=metrics.signals,
    metrics=(metrics.pause_and_go,),
    constants=("phi_v", "phi_max"),
    points="positions",
    figures="formation_mj.papers.pausego.figures",
    rerun="formation_mj.papers.pausego.rerun",
    report_rows=(
        (
            "k_i of robots 2, 3 (iterations) and the bound (11)",
            ("k2_identified", "k2_bound", "k3_identified", "k3_bound"),
        ),
        (
            "sonar: n.a. fraction, false readings, share of clean readings beyond delta_max, "
            "largest clean error [m]",
            ("na_fraction", "false_readings", "readings_beyond_bound", "reading_error_max_m"),
        ),
        ("estimates: contradicted readings rejected, restarts", ("rejected", "resets")),
        (
            "line following: lateral RMS [mm], heading wobble RMS [deg]",
            ("lateral_rms_mm", "wobble_rms_deg"),
        ),
    ),
    report_tables=table1,
    batched=True,
    hypotheses=hypotheses.check,
)
