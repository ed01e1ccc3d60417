"""Rerun sink: a finished run's recorded arrays, sent in column batches to a rerun recording.

The run never depends on rerun; this module only reads ``RunResult.recording`` afterwards.
Everything temporal lies on the ``sim_time`` timeline (a duration, in seconds), decimated to the
scenario's ``run.record_period``, and goes out with one ``rr.send_columns`` call per entity.

The plane is logged in 3D at z = 0 under right-handed, z-up view coordinates, so x points right and
y up as in the paper's figures (rerun's 2D views put y downwards, which would mirror the plane and turn
the counter-clockwise focus of a repulsive field clockwise).

Generic entities, under ``entity_root``, for every paper:

- ``world/front_points``: Points3D at the points the law controls (the paper's ``points`` column:
  front points, pucks, end effectors) [m], one per robot, labelled ``R1``..
- ``world/paths``: static LineStrips3D, the whole path of each of those points.
- ``world/bodies``: Points3D at the axle midpoints (x, y, 0) [m] of wheeled robots.
- ``world/heading``: Arrows3D from each axle midpoint to its controlled point (wheeled robots).

Each paper's ``rerun`` module (``papers/<paper>/rerun.py``) adds its own (desired paths, graph
edges, error series ...), documented there; it draws with the :class:`Sink` helpers below.
"""

import importlib
from pathlib import Path
from uuid import uuid4

import numpy as np
import rerun as rr

from formation_mj.recording import RunResult, decimation
from formation_mj.registry import PAPERS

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
RED = np.array([230, 30, 30, 255], np.uint8)
GREY = np.array([150, 150, 150, 255], np.uint8)


def xyz(points: np.ndarray) -> np.ndarray:
    """(..., 2) planar points -> (..., 3) at z = 0."""
    return np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)


def _join(root: str, path: str) -> str:
    return f"{root.rstrip('/')}/{path}" if root else path


class Sink:
    """One recording, one entity root, one decimated timeline; static and columnar sends."""

    def __init__(self, result: RunResult, rec: rr.RecordingStream, root: str) -> None:
        self.rec, self.root = rec, root
        self.k = decimation(result)
        self.times = [rr.TimeColumn(TIMELINE, duration=result.recording.t[self.k])]
        self.n = result.spec.robots.n
        self.colors = _PALETTE[np.arange(self.n) % len(_PALETTE)]
        self.labels = [f"R{i + 1}" for i in range(self.n)]

    def static(self, path: str, archetype) -> None:
        rr.log(_join(self.root, path), archetype, static=True, recording=self.rec)

    def send(self, path: str, columns: rr.ComponentColumnList) -> None:
        rr.send_columns(
            _join(self.root, path), indexes=self.times, columns=columns, recording=self.rec
        )

    def per_frame(self, count: int) -> np.ndarray:
        return np.full(len(self.k), count)

    def points(self, path: str, xy: np.ndarray, radius: float) -> None:
        """(M, N, 2) points, one per robot per frame, coloured and labelled per robot."""
        self.static(
            path, rr.Points3D.from_fields(colors=self.colors, labels=self.labels, radii=radius)
        )
        self.send(
            path,
            rr.Points3D.columns(positions=xyz(xy).reshape(-1, 3)).partition(self.per_frame(self.n)),
        )

    def segments(
        self, path: str, xy: np.ndarray, pairs: list[tuple[int, int]], labels: list[str]
    ) -> None:
        """A segment xy[:, j] -> xy[:, i] per (j, i) pair per frame (graph edges)."""
        src, dst = np.array([j for j, _ in pairs]), np.array([i for _, i in pairs])
        self.static(
            path, rr.LineStrips3D.from_fields(colors=[[90, 90, 90]], radii=0.005, labels=labels)
        )
        strips = np.stack([xy[:, src], xy[:, dst]], axis=2)  # (M, E, 2 ends, 2)
        self.send(
            path,
            rr.LineStrips3D.columns(strips=xyz(strips).reshape(-1, 2, 3)).partition(
                self.per_frame(len(pairs))
            ),
        )

    def series(self, path: str, values: np.ndarray, names: list[str], colors=None) -> None:
        """(M, S) scalars as S lines under ``path/NAME``."""
        colors = self.colors if colors is None else colors
        for s, name in enumerate(names):
            self.static(
                f"{path}/{name}", rr.SeriesLines(colors=colors[s % len(colors)], names=name)
            )
            self.send(f"{path}/{name}", rr.Scalars.columns(scalars=values[:, s]))


def log_run(result: RunResult, rec: rr.RecordingStream, entity_root: str = "") -> None:
    """Send a run to ``rec``, decimated to the record period, in column batches: the generic
    entities, then the paper's own (its ``rerun`` module).

    Args:
        result: a finished run (its recorded columns, see ``recording.Recording``).
        rec: destination recording stream.
        entity_root: prefix of every entity path ("" for the top level).
    """
    sink = Sink(result, rec, entity_root)
    paper = PAPERS[result.spec.law.kind]
    cols, k = result.recording.columns, sink.k
    points = cols[paper.points][k]
    sink.static("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    if "poses" in cols:  # wheeled robots: bodies, and arrows to the points they steer
        axles = cols["poses"][k, :, :2]
        sink.points("world/bodies", axles, 0.05)
        sink.static("world/heading", rr.Arrows3D.from_fields(colors=sink.colors))
        sink.send(
            "world/heading",
            rr.Arrows3D.columns(
                origins=xyz(axles).reshape(-1, 3), vectors=xyz(points - axles).reshape(-1, 3)
            ).partition(sink.per_frame(sink.n)),
        )
    sink.points("world/front_points", points, 0.02)
    sink.static(
        "world/paths",
        rr.LineStrips3D(
            xyz(points.transpose(1, 0, 2)), colors=sink.colors, radii=0.01, labels=sink.labels
        ),
    )
    if paper.rerun is not None:
        importlib.import_module(paper.rerun).log(sink, result)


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
