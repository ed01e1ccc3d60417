"""Seed 001's rerun entities, beside the generic ones of ``rerun_sink``:

- ``world/safety``: flat Ellipsoids3D, a disc of radius d/2 about each front point: two discs touch
  exactly when their front points are d apart, the distance the repulsive field keeps; a disc
  turns red while that robot's field is active.
- ``world/edges``: LineStrips3D, one segment alpha_j -> alpha_i per formation edge (j, i) per frame.
- ``world/desired``: static LineStrips3D, the leader's reference m(t) (its row of alpha_i*).
- ``plots/error/R<i>``: Scalars, ||alpha_i - alpha_i*|| [m].
- ``plots/distance/min_pair``, ``plots/distance/d``: Scalars, closest front-point pair and d [m].
"""

import numpy as np
import rerun as rr

from formation_mj.geometry import pair_distances
from formation_mj.recording import RunResult
from formation_mj.rerun_sink import GREY, RED, Sink, xyz


def log(sink: Sink, result: RunResult) -> None:
    """Seed 001: m(t), the formation graph, the safety discs, errors and the closest pair."""
    law, cols, k = result.spec.law, result.recording.columns, sink.k
    alpha = cols["front_points"][k]
    sink.static(
        "world/desired",
        rr.LineStrips3D(
            [xyz(cols["front_points_desired"][k, law.leader - 1])],
            colors=[[0, 0, 0]],
            radii=0.01,
            labels=["m(t)"],
        ),
    )
    sink.segments(
        "world/edges",
        alpha,
        [(e.source - 1, e.to - 1) for e in law.edges],
        [f"{e.source}->{e.to}" for e in law.edges],
    )
    active = cols["field_active"][k].reshape(-1)
    sink.send(
        "world/safety",
        rr.Ellipsoids3D.columns(
            centers=xyz(alpha).reshape(-1, 3),
            half_sizes=np.tile([law.d / 2, law.d / 2, 1e-3], (active.size, 1)),
            colors=np.where(active[:, None], RED, GREY),
        ).partition(sink.per_frame(sink.n)),
    )
    sink.series("plots/error", cols["error"][k], sink.labels)
    distance = np.stack([pair_distances(alpha).min(axis=1), np.full(len(k), law.d)], 1)
    sink.series("plots/distance", distance, ["min_pair", "d"], colors=[GREY, RED])
