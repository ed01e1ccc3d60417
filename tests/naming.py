"""Shared by the MJCF tests: every element of a compiled model has a name (Menagerie convention)."""

import mujoco

NAMED = {  # object type -> count attribute of MjModel
    mujoco.mjtObj.mjOBJ_BODY: "nbody",
    mujoco.mjtObj.mjOBJ_JOINT: "njnt",
    mujoco.mjtObj.mjOBJ_GEOM: "ngeom",
    mujoco.mjtObj.mjOBJ_SITE: "nsite",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "nu",
    mujoco.mjtObj.mjOBJ_SENSOR: "nsensor",
    mujoco.mjtObj.mjOBJ_LIGHT: "nlight",
    mujoco.mjtObj.mjOBJ_MATERIAL: "nmat",
}


def unnamed_elements(model: mujoco.MjModel) -> list[str]:
    """``TYPE index`` of every element without a name (the world body is always named)."""
    return [
        f"{obj.name} {k}"
        for obj, count in NAMED.items()
        for k in range(getattr(model, count))
        if not mujoco.mj_id2name(model, obj, k)
    ]
