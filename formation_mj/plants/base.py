"""What every plant shares: stepping a MuJoCo team one control period and stopping on divergence,
and the whole number of physics steps in a control period."""

import math
import time
from collections import deque

import mujoco
import mujoco.batch
import numpy as np

from formation_mj.errors import ConfigError, DivergenceError

# The state a period starts from, enough to replay it bit for bit (MuJoCo is deterministic); a
# mujoco.batch.Batch's state rows are this state.
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# What mj_checkPos and mj_checkVel call huge (mjMAXVAL).
MAXVAL = 1e10

# MuJoCo's own warning texts, collected instead of printed: a divergence quotes them in its one line.
MUJOCO_SAYS: deque[str] = deque(maxlen=4)


def listen_to_mujoco() -> None:
    """Collect MuJoCo's warnings in MUJOCO_SAYS from now on (set when a plant starts: importing
    dm_control installs a handler of its own, which logs them as extra lines)."""
    MUJOCO_SAYS.clear()
    mujoco.set_mju_user_warning(MUJOCO_SAYS.append)


def mujoco_says(kind: int) -> str:
    """MuJoCo's own text of warning ``kind`` since the last clear (another may have fired in the
    same step), or the first text, or ""."""
    key = f" {mujoco.mjtWarning(kind).name.removeprefix('mjWARN_BAD')} "
    return next((t for t in MUJOCO_SAYS if key in t), MUJOCO_SAYS[0] if MUJOCO_SAYS else "")


def check_state(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Have MuJoCo check the state a step made (it checks qpos and qvel before it integrates, not
    after): a non-finite or huge value is a BADQPOS or BADQVEL warning, said to MUJOCO_SAYS."""
    mujoco.mj_checkPos(model, data)
    mujoco.mj_checkVel(model, data)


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


def rows(buffer: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``buffer[index]`` for an (N, k) index, as a view into ``buffer`` (``qpos``, ``qvel``,
    ``ctrl`` of MjData): reading or writing it every period then gathers nothing.

    Robots of one model attached alike have their addresses laid out alike, one run of k per robot
    at a fixed stride; anything else is refused.

    Raises:
        ConfigError: the addresses are not laid out so (a robot model whose joints or motors
            come in another order).
    """
    n, k = index.shape
    start = int(index[0, 0])
    stride = int(index[1, 0]) - start if n > 1 else k
    expected = start + stride * np.arange(n)[:, None] + np.arange(k)
    if stride < k or not np.array_equal(index, expected):
        raise ConfigError(
            "robots.model", "its joints and motors are not laid out alike for every robot"
        )
    windows = np.lib.stride_tricks.sliding_window_view(buffer[start:], k, writeable=True)
    return windows[::stride][:n]


def planar_yaw(q: np.ndarray) -> np.ndarray:
    """(...) yaw [rad] of (..., 7) free-joint qpos rows (x y z qw qx qy qz): a robot's heading."""
    qw, qx, qy, qz = q[..., 3], q[..., 4], q[..., 5], q[..., 6]
    return np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))


def check_finite(state: np.ndarray, step: int, time: float, plant: str) -> None:
    """Stop on a non-finite (N, ...) state, naming the step, the time and the first bad robot."""
    if not np.isfinite(state).all():
        bad = int(np.flatnonzero(~np.isfinite(state).reshape(len(state), -1).all(axis=1))[0])
        raise DivergenceError(
            f"{plant} plant diverged at step {step}, t = {time:.4f} s, robot R{bad + 1}: "
            "non-finite state"
        )


def nonfinite_runs(state: np.ndarray, alive: np.ndarray, step: int, time: float,
                   plant: str) -> dict[int, DivergenceError]:  # fmt: skip
    """The runs of an (R, N, ...) state that ``alive`` (R,) still marks and that turned
    non-finite, each with its error (as :func:`check_finite` names it); marks them dead."""
    finite = np.isfinite(state)
    if finite.all():  # the usual case, in one pass
        return {}
    finite = finite.reshape(*state.shape[:2], -1).all(axis=2)  # (R, N)
    failed = {}
    for r in np.flatnonzero(alive & ~finite.all(axis=1)):
        try:
            check_finite(state[r], step, time, plant)
        except DivergenceError as exc:
            failed[int(r)] = exc
        alive[r] = False
    return failed


class MujocoPlant:
    """What every MuJoCo plant shares: its limits, its integration step and each dof's robot.

    Subclasses set ``model``.
    """

    name = "mujoco"
    max_acceleration = float("inf")
    max_speed = float("inf")  # subclasses with speed-limited motors say their limit
    physics_steps = 0
    limited = True  # motors with control and force ranges
    disturbances = None
    _start: np.ndarray | None = None  # the state a period starts from, for its replay
    _record: np.ndarray | None = None  # a field after each step of the last period (steps)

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


class MujocoTeam(MujocoPlant):
    """One MuJoCo team on one MjData: stepping one control period and stopping on divergence.

    Subclasses set ``model``, ``data``, ``period``, ``substeps`` and ``_dof_robot`` (robot of each
    degree of freedom, -1 for none).
    """

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    def advance(self) -> None:
        """Step the physics through one control period (``steps``)."""
        self.steps(self.substeps)

    def steps(self, n: int) -> None:
        """Step the physics n steps with the controls held; stop on a warning or a non-finite
        state, naming the physics step that failed (the n steps are replayed one by one to find it).

        MuJoCo says the first warning of each kind through its handler (``listen_to_mujoco``), and
        a non-finite or huge qpos, qvel or qacc is one (BADQPOS, BADQVEL, BADQACC): a period with
        nothing said is sound. A step checks qpos and qvel before it integrates, so the state the
        period's last step made is checked here (two loops over nq and nv, in C).
        """
        model, data = self.model, self.data
        if self._start is None:  # the buffer of a period's start state, made once
            self._start = np.empty(mujoco.mj_stateSize(model, _STATE))
            listen_to_mujoco()
            if (said := np.flatnonzero(data.warning.number)).size:  # not to be said again
                names = ", ".join(mujoco.mjtWarning(int(k)).name for k in said)
                raise DivergenceError(f"mujoco plant warned before its first step: {names}")
        mujoco.mj_getState(model, data, self._start, _STATE)
        mujoco.mj_step(model, data, nstep=n)
        check_state(model, data)
        self.physics_steps += n
        if MUJOCO_SAYS:
            self._diverged(n)

    def raw_rate(self, steps: int) -> float:
        """Physics steps per wall second of bare ``mj_step`` on this plant's model, from a copy of
        its state with its commands held: what a closed loop on this model is measured against."""
        data = mujoco.MjData(self.model)
        mujoco.mj_copyData(data, self.model, self.data)
        start = time.perf_counter()
        mujoco.mj_step(self.model, data, nstep=steps)
        return steps / (time.perf_counter() - start)

    def _diverged(self, n: int) -> None:
        """Replay the last n steps from their start, one at a time, up to the step that fails;
        raise.

        A warning of another MjData in this process (MUJOCO_SAYS is MuJoCo's one handler) replays
        to a sound period: then the run goes on."""
        mujoco.mj_setState(self.model, self.data, self._start, _STATE)
        error = replay(self.model, self.data, self.physics_steps - n, n, self._dof_robot)
        if error is not None:
            self.physics_steps = error.step
            raise error


class MujocoBatch(MujocoPlant):
    """R simulations of one MuJoCo team (a ``mujoco.batch.Batch``), stepped one control period at
    a time: what the batched MuJoCo plants share. A run that warns or turns huge or non-finite
    leaves the batch (named by :func:`replay` from its period's start) and the others go on.

    Subclasses call :meth:`_open` and set ``period`` and ``substeps``.
    """

    def _open(self, model: mujoco.MjModel, n: int, runs: int, threads: int) -> None:
        """The batch of ``runs`` simulations of a team of n on ``threads`` threads, and its live
        arrays (qpos, qvel, ctrl: (R, nq), (R, nv), (R, nu)). Island sleeping needs a persistent
        batch; the batch copies the model, so MuJoCo's auto-reset is turned off first."""
        self.model = model
        self._dof_robot = self._robot_dofs(n)
        sleeps = bool(model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP)
        self.batch = mujoco.batch.Batch(model, runs, nthread=threads, persistent=sleeps)
        self.qpos, self.qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.alive = np.ones(runs, dtype=bool)

    @property
    def runs(self) -> int:
        """Number of simulations."""
        return self.batch.nsim

    def start(self) -> None:
        """Forward every simulation from the state written into it (its initial poses)."""
        listen_to_mujoco()
        self.batch.forward()
        if (said := np.flatnonzero(self.batch.warning[:, :, 1].any(axis=0))).size:
            names = ", ".join(mujoco.mjtWarning(int(k)).name for k in said)
            raise DivergenceError(f"mujoco plant warned before its first step: {names}")

    def advance(self) -> dict[int, DivergenceError]:
        """Step the live runs through one control period (``substeps``): the runs that failed in
        it, with their errors."""
        return self.steps(self.substeps)

    def steps(self, n: int, record: str | None = None) -> dict[int, DivergenceError]:
        """Step the live runs n steps with the controls held; returns the runs that warned or made
        a huge or non-finite qpos or qvel (what mj_checkPos and mj_checkVel would say), each with
        the error of its failing physics step (its period replayed step by step). ``record``: an
        MjData field kept after every step into ``_record`` (R, n, ...) (``Batch.rollout``; the
        rows of runs that left the batch keep their last values)."""
        everyone = self.alive.all()
        live = None if everyone else np.flatnonzero(self.alive)
        if live is not None and not live.size:
            return {}
        if everyone:  # the period's start, for a replay (into one buffer, made once)
            if self._start is None:
                self._start = np.empty_like(self.batch.state)
            start = self._start
            np.copyto(start, self.batch.state)
        else:
            start = self.batch.state[live]
        if record is None:
            self.batch.step(ids=live, nstep=n)
        else:  # every step's field, into one buffer made once (a live run's rows only)
            if self._record is None:
                self._record = self.batch.rollout(nstep=n, record=[record])[record]
            elif live is None:
                self.batch.rollout(nstep=n, record=[record], out={record: self._record})
            else:
                self._record[live] = self.batch.rollout(nstep=n, record=[record], ids=live)[record]
        first, self.physics_steps = self.physics_steps, self.physics_steps + n
        ids = np.arange(self.runs) if everyone else live
        # warning: (R, nwarning, 2) of mjWarningStat (lastinfo, number); what mj_checkPos and
        # mj_checkVel call bad: not within MAXVAL (a NaN fails every comparison)
        warning, qpos, qvel = self.batch.warning, self.qpos, self.qvel
        if not everyone:
            warning, qpos, qvel = warning[live], qpos[live], qvel[live]
        said = warning[:, :, 1]
        if np.abs(qpos).max() <= MAXVAL and np.abs(qvel).max() <= MAXVAL and not said.any():
            return {}  # the usual period: every run sound, in three passes
        sound = (np.abs(qpos) <= MAXVAL).all(axis=1) & (np.abs(qvel) <= MAXVAL).all(axis=1)
        sound &= ~said.any(axis=1)
        failed = {}
        for j in np.flatnonzero(~sound):
            r = int(ids[j])
            self.alive[r] = False
            data = mujoco.MjData(self.model)
            mujoco.mj_setState(self.model, data, start[j], _STATE)
            error = replay(self.model, data, first, n, self._dof_robot)
            failed[r] = error or DivergenceError(
                f"mujoco plant diverged in physics steps {first + 1}-{first + n}, run {r}: "
                "its simulation warned"
            )
        return failed

    def raw_rate(self, steps: int) -> float:
        """Simulation-steps per wall second of ``Batch.step`` alone on this plant's batch (its
        model, runs and threads), from the runs' last states with their last commands held: what
        the closed loop of the batch is measured against (a batch of one: bare stepping of its
        one simulation). Steps the live runs on: call it after the runs."""
        live = np.flatnonzero(self.alive)
        if not live.size:
            return float("nan")
        start = time.perf_counter()
        self.batch.step(ids=None if live.size == self.runs else live, nstep=steps)
        return live.size * steps / (time.perf_counter() - start)


def replay(
    model: mujoco.MjModel, data: mujoco.MjData, first: int, n: int, dof_robot: np.ndarray
) -> DivergenceError | None:
    """Step ``data`` (at the start of a period whose first physics step is number ``first + 1``)
    one step at a time through the period's n steps, up to the step that warns: its error, naming
    the step, its time, the robots (``dof_robot``: robot of each dof, -1 for none) and joints, and
    MuJoCo's own text; None where the period replays sound (a warning of another MjData in this
    process)."""
    data.warning.number[:] = 0
    MUJOCO_SAYS.clear()
    failed = 0  # steps replayed up to the one that fails
    while failed < n:
        failed += 1
        began = data.time
        mujoco.mj_step(model, data)
        if not (data.warning.number > 0).any():  # its own warnings first, as they came
            check_state(model, data)  # then the state it made, as advance checks it
        if (fresh := np.flatnonzero(data.warning.number)).size:
            break
    else:  # nothing failed: the period stands as replayed (MuJoCo is deterministic)
        MUJOCO_SAYS.clear()
        return None
    kind = int(fresh[0])
    bad_dofs = warning_dofs(model, kind, int(data.warning.lastinfo[kind]))
    said = mujoco_says(kind)
    what = f"MuJoCo warning {mujoco.mjtWarning(kind).name}" + (f" ({said})" * bool(said))
    robots = sorted({int(dof_robot[d]) for d in bad_dofs if dof_robot[d] >= 0})
    who = ", ".join(f"R{i + 1}" for i in robots) or "unknown robot"
    joint = mujoco.mjtObj.mjOBJ_JOINT
    joints = sorted({mujoco.mj_id2name(model, joint, model.dof_jntid[d]) for d in bad_dofs})
    where = f" (joint {', '.join(j or '?' for j in joints)})" if joints else ""
    error = DivergenceError(
        f"mujoco plant diverged in physics step {first + failed}, from "
        f"t = {began:.4f} s, {who}{where}: {what}"
    )
    error.step = first + failed
    return error


def warning_dofs(model: mujoco.MjModel, kind: int, info: int) -> np.ndarray:
    """Dofs a warning's ``lastinfo`` points at: its meaning depends on the warning."""
    w = mujoco.mjtWarning
    if kind == w.mjWARN_BADQPOS and 0 <= info < model.nq:  # a qpos address
        joint = np.flatnonzero(model.jnt_qposadr <= info).max()
        return np.array([model.jnt_dofadr[joint]])
    if kind == w.mjWARN_BADCTRL and 0 <= info < model.nu:  # an actuator
        return np.array([model.jnt_dofadr[model.actuator_trnid[info, 0]]])
    if kind in (w.mjWARN_BADQVEL, w.mjWARN_BADQACC) and 0 <= info < model.nv:  # a dof
        return np.array([info])
    return np.array([], dtype=int)
