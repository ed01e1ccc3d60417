"""Rerun sink: a finished run's recorded arrays, sent in column batches to a rerun recording.

The run never depends on rerun; this module only reads ``RunResult.recording`` afterwards.
Everything temporal lies on the ``sim_time`` timeline (a duration, in seconds), decimated to the
scenario's ``run.record_period``, and goes out with one ``rr.send_columns`` call per entity.

Entity layout, under ``entity_root``:

The plane is logged in 3D at z = 0 under right-handed, z-up view coordinates, so x points right and
y up as in the paper's figures (rerun's 2D views put y downwards, which would mirror the plane and turn
the counter-clockwise focus of the repulsive field clockwise).

- ``world/bodies``: Points3D at the axle midpoints (x, y, 0) [m], one per robot, labelled ``R1``..
- ``world/heading``: Arrows3D from each axle midpoint to its front point (length l, along theta).
- ``world/front_points``: Points3D at the front points alpha_i [m].
- ``world/safety``: flat Ellipsoids3D, a disc of radius d/2 about each front point: two discs touch
  exactly when their front points are d apart, the distance the repulsive field keeps; a disc
  turns red while that robot's field is active.
- ``world/edges``: LineStrips3D, one segment alpha_j -> alpha_i per formation edge (j, i) per frame.
- ``world/paths``: static LineStrips3D, the whole front-point path of each robot.
- ``world/desired``: static LineStrips3D, the leader's reference m(t) (its row of alpha_star).
- ``plots/error/R<i>``: Scalars, ||alpha_i - alpha_i*|| [m].
- ``plots/distance/min_pair``, ``plots/distance/d``: Scalars, closest front-point pair and d [m].
"""

from pathlib import Path
from uuid import uuid4

import numpy as np
import rerun as rr

from formation_mj.metrics import pair_distances
from formation_mj.runner import RunResult, decimation

TIMELINE = "sim_time"
_PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
        [214, 39, 40],
    ],
    dtype=np.uint8,
)
_RED = np.array([230, 30, 30, 255], np.uint8)
_GREY = np.array([150, 150, 150, 255], np.uint8)


def _xyz(points: np.ndarray) -> np.ndarray:
    """(..., 2) planar points -> (..., 3) at z = 0."""
    return np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)


def _join(root: str, path: str) -> str:
    return f"{root.rstrip('/')}/{path}" if root else path


def log_run(result: RunResult, rec: rr.RecordingStream, entity_root: str = "") -> None:
    """Send a run to ``rec``, decimated to the record period, in column batches.

    Args:
        result: a finished run; reads ``recording.t`` (K,) [s] and the columns ``poses`` (K, N, 3),
            ``alpha`` and ``alpha_star`` (K, N, 2) [m], ``error`` (K,N) [m], ``field_active`` (K,N).
        rec: destination recording stream.
        entity_root: prefix of every entity path ("" for the top level).
    """
    law = result.spec.law
    cols = result.recording.columns
    k = decimation(result)
    m = len(k)
    poses, alpha = cols["poses"][k], cols["alpha"][k]
    n = alpha.shape[1]
    colors = _PALETTE[np.arange(n) % len(_PALETTE)]
    labels = [f"R{i + 1}" for i in range(n)]
    times = [rr.TimeColumn(TIMELINE, duration=result.recording.t[k])]
    per_frame = np.full(m, n)

    def path(p: str) -> str:
        return _join(entity_root, p)

    def send(p: str, columns: rr.ComponentColumnList) -> None:
        rr.send_columns(path(p), indexes=times, columns=columns, recording=rec)

    # Static styling and the time-independent geometry.
    rr.log(path("world"), rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)
    for p, radius in (("world/bodies", 0.05), ("world/front_points", 0.02)):
        rr.log(
            path(p),
            rr.Points3D.from_fields(colors=colors, labels=labels, radii=radius),
            static=True,
            recording=rec,
        )
    rr.log(
        path("world/heading"), rr.Arrows3D.from_fields(colors=colors), static=True, recording=rec
    )
    rr.log(
        path("world/paths"),
        rr.LineStrips3D(_xyz(alpha.transpose(1, 0, 2)), colors=colors, radii=0.01, labels=labels),
        static=True,
        recording=rec,
    )
    rr.log(
        path("world/desired"),
        rr.LineStrips3D(
            [_xyz(cols["alpha_star"][k, law.leader - 1])],
            colors=[[0, 0, 0]],
            radii=0.01,
            labels=["m(t)"],
        ),
        static=True,
        recording=rec,
    )
    edge_labels = [f"{e.source}->{e.to}" for e in law.edges]
    rr.log(
        path("world/edges"),
        rr.LineStrips3D.from_fields(colors=[[90, 90, 90]], radii=0.005, labels=edge_labels),
        static=True,
        recording=rec,
    )

    # Temporal geometry: each row of a column holds that frame's instances (N robots, E edges).
    send(
        "world/bodies",
        rr.Points3D.columns(positions=_xyz(poses[..., :2]).reshape(-1, 3)).partition(per_frame),
    )
    heading = np.stack([np.cos(poses[..., 2]), np.sin(poses[..., 2])], -1) * law.front_point
    send(
        "world/heading",
        rr.Arrows3D.columns(
            origins=_xyz(poses[..., :2]).reshape(-1, 3), vectors=_xyz(heading).reshape(-1, 3)
        ).partition(per_frame),
    )
    send(
        "world/front_points",
        rr.Points3D.columns(positions=_xyz(alpha).reshape(-1, 3)).partition(per_frame),
    )
    active = cols["field_active"][k].reshape(-1)
    send(
        "world/safety",
        rr.Ellipsoids3D.columns(
            centers=_xyz(alpha).reshape(-1, 3),
            half_sizes=np.tile([law.d / 2, law.d / 2, 1e-3], (m * n, 1)),
            colors=np.where(active[:, None], _RED, _GREY),
        ).partition(per_frame),
    )
    src = np.array([e.source - 1 for e in law.edges])
    dst = np.array([e.to - 1 for e in law.edges])
    segments = np.stack([alpha[:, src], alpha[:, dst]], axis=2)  # (M, E, 2 ends, 2)
    send(
        "world/edges",
        rr.LineStrips3D.columns(strips=_xyz(segments).reshape(-1, 2, 3)).partition(
            np.full(m, len(law.edges))
        ),
    )

    # Time series, one scalar per frame.
    error = cols["error"][k]
    for i in range(n):
        rr.log(
            path(f"plots/error/{labels[i]}"),
            rr.SeriesLines(colors=colors[i], names=labels[i]),
            static=True,
            recording=rec,
        )
        send(f"plots/error/{labels[i]}", rr.Scalars.columns(scalars=error[:, i]))
    rr.log(
        path("plots/distance/d"), rr.SeriesLines(colors=_RED, names="d"), static=True, recording=rec
    )
    send("plots/distance/min_pair", rr.Scalars.columns(scalars=pair_distances(alpha).min(axis=1)))
    send("plots/distance/d", rr.Scalars.columns(scalars=np.full(m, law.d)))


def _stream() -> rr.RecordingStream:
    return rr.RecordingStream("formation-mj", recording_id=uuid4())


def save(result: RunResult, path: str | Path) -> None:
    """Write a run to an .rrd file that the rerun viewer opens (``rerun run.rrd``)."""
    rec = _stream()
    rec.save(path)
    log_run(result, rec)
    rec.flush()
    rec.disconnect()


def spawn(result: RunResult) -> None:
    """Start a rerun viewer and send it a run."""
    rec = _stream()
    rec.spawn()
    log_run(result, rec)
    rec.flush()
