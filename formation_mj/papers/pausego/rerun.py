"""Seed 003's rerun entities (see ``rerun_sink`` for the generic ones): the track, the sonar
readings and rays, the light sensors' spots, and each follower's estimate of its pursuant as
arcs."""

import numpy as np
import rerun as rr

from formation_mj.papers.pausego.metrics import pursuit_gaps
from formation_mj.recording import RunResult
from formation_mj.rerun_sink import Sink, xyz


def arc(radius: float, start: float, lo: float, hi: float, lift: float) -> np.ndarray:
    """(M, 3) points of the circle's arc at phases start - hi .. start - lo (the pursuant's
    possible places behind robot i), slightly inside the track so that arcs stay apart."""
    phase = start - np.linspace(lo, hi, max(2, int(abs(hi - lo) / 0.02)))
    return xyz((radius - lift) * np.stack([np.cos(phase), np.sin(phase)], 1))


def strips(sink: Sink, path: str, lines, counts: np.ndarray, **style) -> None:
    """Line strips under ``path``, ``counts[f]`` of them in frame f (none where none)."""
    sink.static(path, rr.LineStrips3D.from_fields(**style))
    if len(lines):
        sink.send(path, rr.LineStrips3D.columns(strips=lines).partition(counts))


def segments(sink: Sink, path: str, ends: np.ndarray, shown: np.ndarray, **style) -> None:
    """(M, ..., 2, 2) planar segments where ``shown`` (M, ...) holds, per frame."""
    per_frame = shown.reshape(len(shown), -1).sum(axis=1)
    strips(sink, path, xyz(ends[shown]), per_frame, **style)


def log(sink: Sink, result: RunResult) -> None:
    """The taped circle, the sonar's proximity readings (segments from each robot, behind and
    ahead, along the chord they imply), its rays at each servo position and the light sensors'
    spots (MuJoCo), and Gamma_{i,i-1}(kp | kp) drawn as arcs on the circle."""
    track, cols, k = result.spec.robots.track, result.recording.columns, sink.k
    ring = np.linspace(0, 2 * np.pi, 361)
    circle = track.radius * np.stack([np.cos(ring), np.sin(ring)], 1)
    sink.static("world/track", rr.LineStrips3D([xyz(circle)], colors=[[20, 20, 20]], radii=0.0095))
    theta, readings = cols["phases"][k], cols["readings"][k]
    on_circle = track.radius * np.stack([np.cos(theta), np.sin(theta)], -1)  # (M, N, 2)
    # a reading d~ behind or ahead puts the other robot at the chord's end: phase 2 asin(d / 2R)
    for side, sign, name in ((0, -1, "behind"), (1, 1, "ahead")):
        d = readings[:, :, side]
        gap = 2 * np.arcsin(np.clip(np.nan_to_num(d, nan=0.0) / (2 * track.radius), 0, 1))
        far = theta + sign * gap
        ends = np.stack([on_circle, track.radius * np.stack([np.cos(far), np.sin(far)], -1)], -2)
        segments(sink, f"world/sonar/{name}", ends, np.isfinite(d), colors=[[30, 90, 220]])
    # the sonar's rays at the sweep, one per servo position that got a return (MuJoCo plant)
    beams = cols["beams"][k]  # (M, N, 2P, 4): x0, y0, x1, y1
    rays = beams.reshape(*beams.shape[:-1], 2, 2)
    segments(sink, "world/sonar/rays", rays, np.isfinite(beams[..., 2]), colors=[[240, 160, 0]])
    # the light sensors' spots at the end of a go, grey by what they read (black tape dark)
    lights = cols["lights"][k].reshape(len(k), -1, 3)  # (M, N * S, 3)
    lit = np.isfinite(lights[..., 0])
    if lit.any():
        shade = (255 * np.clip(lights[..., 2][lit], 0, 1)).astype(np.uint8)
        sink.static("world/light_hits", rr.Points3D.from_fields(radii=0.004))
        sink.send(
            "world/light_hits",
            rr.Points3D.columns(
                positions=xyz(lights[..., :2][lit]), colors=np.stack([shade] * 3, -1)
            ).partition(lit.sum(axis=1)),
        )
    pieces = cols["pursuit"][k]
    for i in range(1, sink.n):
        kept = [[(lo, hi) for lo, hi in pieces[f, i] if np.isfinite(lo)] for f in range(len(k))]
        arcs = [arc(track.radius, theta[f, i], lo, hi, 0.03 * i) for f in range(len(k))
                for lo, hi in kept[f]]  # fmt: skip
        color = sink.colors[i % len(sink.colors)]
        counts = np.array([len(c) for c in kept])
        strips(sink, f"world/estimates/R{i + 1}", arcs, counts, colors=[color], radii=0.008)
    gaps = pursuit_gaps(result)[k]
    sink.series(
        "plots/relative_phase", gaps[:, 1:], [f"Theta_{i + 1}_{i}" for i in range(1, sink.n)]
    )
