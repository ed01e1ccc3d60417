"""Seed 000's rerun entities (see ``rerun_sink`` for the generic ones)."""

import numpy as np
import rerun as rr

from formation_mj.recording import RunResult
from formation_mj.rerun_sink import Sink, xyz


def log(sink: Sink, result: RunResult) -> None:
    """Seed 000: the desired circle, the ring of neighbours, spacing and radius errors, events."""
    law, cols, k = result.spec.law, result.recording.columns, sink.k
    points = cols["positions"][k]
    phase = np.linspace(0, 2 * np.pi, 181)
    circle = np.array(law.target) + law.radius * np.stack([np.cos(phase), np.sin(phase)], 1)
    sink.static(
        "world/desired",
        rr.LineStrips3D([xyz(circle)], colors=[[0, 0, 0]], radii=0.002 * law.radius, labels=["r"]),
    )
    n = sink.n
    sink.segments(
        "world/edges",
        points,
        [((i + 1) % n, i) for i in range(n)],
        [f"{(i + 1) % n + 1}->{i + 1}" for i in range(n)],
    )
    sink.series(
        "plots/spacing_error", np.abs(cols["alpha"][k] - np.array(law.desired_angles)), sink.labels
    )
    sink.series("plots/radius", cols["radius"][k], sink.labels)
    # events are counted per record period, so none between two logged frames is lost
    events = np.add.reduceat(cols["event"].astype(int), k, axis=0)
    sink.series("plots/events_per_record_period", events, sink.labels)
