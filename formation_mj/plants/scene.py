"""Compose a scene: N robot MJCFs (one model for all, or one each) on an arena at planar poses."""

from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from formation_mj.resources import mjcf_path

if TYPE_CHECKING:  # dm_control is imported when a scene is composed: an ideal run never needs it
    from dm_control import mjcf


def compose(
    robot: str | Sequence[str],
    poses: np.ndarray,
    arena: str = "arena",
    freejoint: bool = True,
) -> "mjcf.RootElement":
    """Attach one fresh copy of a robot MJCF per pose to ``mjcf/ARENA.xml``.

    Robot i (from 0) is namespaced ``r{i+1}``, so its elements are ``r1/chassis``,
    ``r1/left_wheel_motor`` and so on; its free joint is ``r{i+1}/root``.

    Args:
        robot: robot file stem under ``mjcf/``, e.g. ``"diffdrive"``, used for every robot; or a
            sequence of N stems, one per robot in pose order (a heterogeneous team, e.g.
            ``["arm2", "arm2", "arm3"]``).
        poses: (N, 3) array of x [m], y [m], theta [rad] of each robot's root body (chassis origin
            at floor height).
        arena: arena file stem under ``mjcf/``.
        freejoint: add the free joint ``r{i}/root`` (wheeled robots). False for robots that carry
            their own joints (``point``, ``arm2``, ``arm3``): the frame is then fixed and
            world-aligned at (x, y, 0) and theta is ignored, so slide axes are the world axes and
            an arm moves in the world x-z plane through (x, y).

    Returns:
        The composed MJCF root element.

    Raises:
        ValueError: poses is not (N, 3), or a sequence of robots does not have N entries.
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {poses.shape}")
    from dm_control import mjcf

    robots = [robot] * len(poses) if isinstance(robot, str) else list(robot)
    if len(robots) != len(poses):
        raise ValueError(f"{len(robots)} robot models for {len(poses)} poses")
    root = mjcf.from_path(str(mjcf_path(arena)))
    for i, ((x, y, theta), name) in enumerate(zip(poses, robots, strict=True)):
        model = mjcf.from_path(str(mjcf_path(name)))  # fresh: a model can be attached only once
        model.model = f"r{i + 1}"
        frame = root.worldbody.attach(model)
        frame.pos = [x, y, 0.0]
        if freejoint:
            frame.quat = [np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)]  # yaw about +z
            frame.add("freejoint", name="root")
    return root


def compile_scene(root: "mjcf.RootElement") -> mujoco.MjModel:
    """Compile a composed scene.

    Args:
        root: MJCF root element, e.g. from :func:`compose`.

    Returns:
        The compiled model.
    """
    return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
