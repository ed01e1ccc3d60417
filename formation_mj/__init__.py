"""formation-mj: published multi-robot formation laws on MuJoCo, checked against their papers."""

import os

# dm_control picks a GL backend at import: headless unless the user asked for one.
os.environ.setdefault("MUJOCO_GL", "disable")

__version__ = "0.1.0"
