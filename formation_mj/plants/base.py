"""What every plant shares: stepping a MuJoCo team one control period and stopping on divergence,
and the whole number of physics steps in a control period."""

import math

import mujoco
import numpy as np

from formation_mj.errors import ConfigError, DivergenceError


def period_ratio(period: float, timestep: float, key: str) -> int:
    """Whole number of physics steps of ``timestep`` [s] in one control ``period`` [s].

    Raises:
        ConfigError: naming ``key``, the scenario key that set the period.
    """
    ratio = period / timestep
    n = round(ratio)
    if n < 1 or not math.isclose(ratio, n, rel_tol=1e-9):
        raise ConfigError(
            key, f"{period} s is not a whole multiple of the MJCF timestep {timestep} s"
        )
    return n


def check_finite(state: np.ndarray, step: int, time: float, plant: str) -> None:
    """Stop on a non-finite (N, ...) state, naming the step, the time and the first bad robot."""
    if not np.isfinite(state).all():
        bad = int(np.flatnonzero(~np.isfinite(state).reshape(len(state), -1).all(axis=1))[0])
        raise DivergenceError(
            f"{plant} plant diverged at step {step}, t = {time:.4f} s, robot R{bad + 1}: "
            "non-finite state"
        )


class MujocoTeam:
    """What every MuJoCo plant shares: stepping one control period and stopping on divergence.

    Subclasses set ``model``, ``data``, ``period``, ``substeps`` and ``_dof_robot`` (robot of each
    degree of freedom, -1 for none).
    """

    name = "mujoco"
    max_acceleration = float("inf")
    physics_steps = 0
    limited = True  # motors with control and force ranges
    disturbances = None

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """MuJoCo's integration step [s], from the MJCF."""
        return float(self.model.opt.timestep)

    def _robot_dofs(self, n: int) -> np.ndarray:
        """(nv,) robot index of each dof, from the root body of ``r{i}/chassis``.

        Also turns off MuJoCo's auto-reset: on a bad state MuJoCo would silently put the robots back
        at their initial pose and the clock at 0, hiding when and where the run diverged.
        """
        model = self.model
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        owner = np.full(model.nv, -1)
        for i in range(n):
            chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"r{i + 1}/chassis")
            owner[model.body_rootid[model.dof_bodyid] == model.body_rootid[chassis]] = i
        return owner

    def advance(self) -> None:
        """Step the physics through one control period; stop on a warning or a non-finite state."""
        before = self.data.warning.number.copy()
        start_qvel = self.data.qvel.copy()  # to name the culprit if the period blows up
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.physics_steps += self.substeps
        fresh = np.flatnonzero(self.data.warning.number > before)
        finite = np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()
        if fresh.size == 0 and finite:
            return
        if finite:
            kind = int(fresh[0])
            bad_dofs = self._warning_dofs(kind, int(self.data.warning.lastinfo[kind]))
            what = f"MuJoCo warning {mujoco.mjtWarning(kind).name}"
        else:
            # a NaN spreads to every body the constraint solver couples within one step, so name
            # the robot whose state was already bad, or else the fastest one, at the period's start
            bad = ~np.isfinite(start_qvel)
            bad_dofs = (
                np.flatnonzero(bad) if bad.any() else np.array([np.argmax(np.abs(start_qvel))])
            )
            what = "non-finite state"
        robots = sorted({int(self._dof_robot[k]) for k in bad_dofs if self._dof_robot[k] >= 0})
        who = ", ".join(f"R{i + 1}" for i in robots) or "unknown robot"
        raise DivergenceError(
            f"mujoco plant diverged at physics step {self.physics_steps}, "
            f"t = {self.time:.4f} s, {who}: {what}"
        )

    def _warning_dofs(self, kind: int, info: int) -> np.ndarray:
        """Dofs a warning's ``lastinfo`` points at: its meaning depends on the warning."""
        model, w = self.model, mujoco.mjtWarning
        if kind == w.mjWARN_BADQPOS and 0 <= info < model.nq:  # a qpos address
            joint = np.flatnonzero(model.jnt_qposadr <= info).max()
            return np.array([model.jnt_dofadr[joint]])
        if kind == w.mjWARN_BADCTRL and 0 <= info < model.nu:  # an actuator
            return np.array([model.jnt_dofadr[model.actuator_trnid[info, 0]]])
        if kind in (w.mjWARN_BADQVEL, w.mjWARN_BADQACC) and 0 <= info < model.nv:  # a dof
            return np.array([info])
        return np.array([], dtype=int)
