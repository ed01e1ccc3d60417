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


class _Sink:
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
            rr.Points3D.columns(positions=_xyz(xy).reshape(-1, 3)).partition(
                self.per_frame(self.n)
            ),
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
            rr.LineStrips3D.columns(strips=_xyz(strips).reshape(-1, 2, 3)).partition(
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
    """Send a run to ``rec``, decimated to the record period, in column batches.

    Args:
        result: a finished run (its recorded columns, see ``runner.Recording``).
        rec: destination recording stream.
        entity_root: prefix of every entity path ("" for the top level).
    """
    sink = _Sink(result, rec, entity_root)
    cols, k = result.recording.columns, sink.k
    sink.static("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    if "poses" in cols:  # wheeled robots: bodies and headings
        poses = cols["poses"][k]
        sink.points("world/bodies", poses[..., :2], 0.05)
        ell = (
            result.spec.law.front_point
            if result.spec.law.kind == "tvf"
            else (result.spec.robots.front_point)
        )
        heading = np.stack([np.cos(poses[..., 2]), np.sin(poses[..., 2])], -1) * ell
        sink.static("world/heading", rr.Arrows3D.from_fields(colors=sink.colors))
        sink.send(
            "world/heading",
            rr.Arrows3D.columns(
                origins=_xyz(poses[..., :2]).reshape(-1, 3), vectors=_xyz(heading).reshape(-1, 3)
            ).partition(sink.per_frame(sink.n)),
        )
    kind = result.spec.law.kind
    points = cols[{"tvf": "alpha", "circle": "positions", "taskspace": "x"}[kind]][k]
    sink.points("world/front_points", points, 0.02)
    sink.static(
        "world/paths",
        rr.LineStrips3D(
            _xyz(points.transpose(1, 0, 2)), colors=sink.colors, radii=0.01, labels=sink.labels
        ),
    )
    {"tvf": _log_tvf, "circle": _log_circle, "taskspace": _log_taskspace}[kind](
        sink, result, points
    )


def _log_tvf(sink: _Sink, result: RunResult, alpha: np.ndarray) -> None:
    """Seed 001: m(t), the formation graph, the safety discs, errors and the closest pair."""
    law, cols, k = result.spec.law, result.recording.columns, sink.k
    sink.static(
        "world/desired",
        rr.LineStrips3D(
            [_xyz(cols["alpha_star"][k, law.leader - 1])],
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
            centers=_xyz(alpha).reshape(-1, 3),
            half_sizes=np.tile([law.d / 2, law.d / 2, 1e-3], (active.size, 1)),
            colors=np.where(active[:, None], _RED, _GREY),
        ).partition(sink.per_frame(sink.n)),
    )
    sink.series("plots/error", cols["error"][k], sink.labels)
    distance = np.stack([pair_distances(alpha).min(axis=1), np.full(len(k), law.d)], 1)
    sink.series("plots/distance", distance, ["min_pair", "d"], colors=[_GREY, _RED])


def _log_circle(sink: _Sink, result: RunResult, points: np.ndarray) -> None:
    """Seed 000: the desired circle, the ring of neighbours, spacing and radius errors, events."""
    law, cols, k = result.spec.law, result.recording.columns, sink.k
    phase = np.linspace(0, 2 * np.pi, 181)
    circle = np.array(law.target) + law.radius * np.stack([np.cos(phase), np.sin(phase)], 1)
    sink.static(
        "world/desired",
        rr.LineStrips3D([_xyz(circle)], colors=[[0, 0, 0]], radii=0.002 * law.radius, labels=["r"]),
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


def _log_taskspace(sink: _Sink, result: RunResult, x: np.ndarray) -> None:
    """Seed 004, in the arms' task plane (the paper's (x, y) on the ground plane of the viewer):
    x_0(t), the arms as polylines of their joints, the estimates, and the error series."""
    from formation_mj.laws import arm_models

    spec, cols, k = result.spec, result.recording.columns, sink.k
    law, t = spec.law, result.recording.t[k]
    c, r, w = law.leader_center, law.leader_radius, law.leader_rate
    ref = np.column_stack([c[0] + r * np.sin(w * t), c[1] - r * np.cos(w * t)])
    sink.static(
        "world/desired",
        rr.LineStrips3D([_xyz(ref)], colors=[[0, 0, 0]], radii=0.01, labels=["x_0"]),
    )
    sink.static(
        "world/leader", rr.Points3D.from_fields(colors=[[0, 0, 0]], radii=0.04, labels=["x_0"])
    )
    sink.send("world/leader", rr.Points3D.columns(positions=_xyz(ref)).partition(sink.per_frame(1)))
    sink.points("world/estimates", cols["x_hat"][k], 0.015)
    # each arm: base, joints, end effector, from q and the true link lengths (Pinocchio's model)
    arms = arm_models(spec.robots.models)
    links = max(arm.n for arm in arms)
    joints = np.zeros((len(k), sink.n, links + 1, 2))
    for i, arm in enumerate(arms):
        phi = np.cumsum(cols["q"][k, i, : arm.n], axis=1)
        steps = arm.link_lengths[:, None] * np.stack([np.cos(phi), np.sin(phi)], -1)  # (M, n, 2)
        joints[:, i, 1 : arm.n + 1] = np.cumsum(steps, axis=1)
        joints[:, i, arm.n + 1 :] = joints[:, i, arm.n : arm.n + 1]  # pad 2-link arms
    strips = _xyz(joints).reshape(-1, links + 1, 3)
    sink.static("world/arms", rr.LineStrips3D.from_fields(colors=sink.colors, radii=0.01))
    sink.send(
        "world/arms",
        rr.LineStrips3D.columns(strips=strips).partition(sink.per_frame(sink.n)),
    )
    sink.series("plots/x_tilde", np.linalg.norm(cols["x_tilde"][k], axis=-1), sink.labels)
    sink.series("plots/x_tilde_dot", np.linalg.norm(cols["x_tilde_dot"][k], axis=-1), sink.labels)
    sink.series("plots/formation_error", cols["formation_error"][k], sink.labels)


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
