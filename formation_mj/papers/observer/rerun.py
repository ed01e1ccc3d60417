"""Seed 002's rerun entities, beside the generic ones of ``rerun_sink``:

- ``world/leader``: Points3D, the virtual leader (x_0, y_0) per frame.
- ``world/leader_path``: static LineStrips3D, its whole path.
- ``world/square``: LineStrips3D, the closed polygon R1 -> ... -> RN -> R1 per frame.
- ``world/graph``: LineStrips3D, one segment j -> i per communication edge a_ij > 0.
- ``plots/objectives/<name>``: Scalars, the errors of (3.7), (3.11), (3.12) and the observers.
"""

import numpy as np
import rerun as rr

from formation_mj.papers.observer.metrics import signals
from formation_mj.recording import RunResult
from formation_mj.rerun_sink import GREY, RED, Sink, xyz


def log(sink: Sink, result: RunResult) -> None:
    """Seed 002: the leader, the square, the graph and the objectives."""
    cols, k, n = result.recording.columns, sink.k, sink.n
    lead = cols["leader"][:, :2]
    sink.static(
        "world/leader_path",
        rr.LineStrips3D([xyz(lead)], colors=[[0, 0, 0]], radii=0.01, labels=["q_0"]),
    )
    sink.static(
        "world/leader", rr.Points3D.from_fields(colors=[[0, 0, 0]], labels=["leader"], radii=0.04)
    )
    sink.send(
        "world/leader", rr.Points3D.columns(positions=xyz(lead[k])).partition(sink.per_frame(1))
    )
    xy = cols["positions"][k]
    ring = [(i, (i + 1) % n) for i in range(n)]
    sink.segments("world/square", xy, ring, [f"R{i + 1}-R{j + 1}" for i, j in ring])
    a, _ = result.spec.law.graph(n)
    edges = [(int(j), int(i)) for i, j in np.argwhere(a > 0)]
    sink.segments("world/graph", xy, edges, [f"{j + 1}->{i + 1}" for j, i in edges])
    series = signals(result)
    names = ["observer_error", "heading_error", "formation_error", "centroid_error"]
    sink.series(
        "plots/objectives",
        np.stack([series[m][k] for m in names], 1),
        names,
        colors=[RED, GREY, [40, 120, 220, 255], [40, 160, 60, 255]],
    )
