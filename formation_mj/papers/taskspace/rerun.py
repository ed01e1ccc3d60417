"""Seed 004's rerun entities (see ``rerun_sink`` for the generic ones)."""

import numpy as np
import rerun as rr

from formation_mj.dynamics import arm_model
from formation_mj.recording import RunResult
from formation_mj.rerun_sink import Sink, xyz


def log(sink: Sink, result: RunResult) -> None:
    """Seed 004, in the arms' task plane (the paper's (x, y) on the ground plane of the viewer):
    x_0(t), the arms as polylines of their joints, the estimates, and the error series."""
    spec, cols, k = result.spec, result.recording.columns, sink.k
    law, t = spec.law, result.recording.t[k]
    ref = law.leader().path(t)
    sink.static(
        "world/desired",
        rr.LineStrips3D([xyz(ref)], colors=[[0, 0, 0]], radii=0.01, labels=["x_0"]),
    )
    sink.static(
        "world/leader", rr.Points3D.from_fields(colors=[[0, 0, 0]], radii=0.04, labels=["x_0"])
    )
    sink.send("world/leader", rr.Points3D.columns(positions=xyz(ref)).partition(sink.per_frame(1)))
    sink.points("world/estimates", cols["x_hat"][k], 0.015)
    # each arm: shoulder, joints, end effector at its true link lengths (Pinocchio's kinematics)
    arms = [arm_model(name) for name in spec.robots.models]
    links = max(arm.n for arm in arms)
    joints = np.zeros((len(k), sink.n, links + 1, 2))
    for i, arm in enumerate(arms):
        for f, row in enumerate(k):
            joints[f, i, : arm.n + 1] = arm.joint_points(cols["q"][row, i, : arm.n])
        joints[:, i, arm.n + 1 :] = joints[:, i, arm.n : arm.n + 1]  # pad 2-link arms
    strips = xyz(joints).reshape(-1, links + 1, 3)
    sink.static("world/arms", rr.LineStrips3D.from_fields(colors=sink.colors, radii=0.01))
    sink.send(
        "world/arms",
        rr.LineStrips3D.columns(strips=strips).partition(sink.per_frame(sink.n)),
    )
    sink.series("plots/x_tilde", np.linalg.norm(cols["x_tilde"][k], axis=-1), sink.labels)
    sink.series("plots/x_tilde_dot", np.linalg.norm(cols["x_tilde_dot"][k], axis=-1), sink.labels)
    sink.series("plots/formation_error", cols["formation_error"][k], sink.labels)
