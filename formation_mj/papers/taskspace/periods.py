"""Seed 004's closed loops as compiled calls: the law's kernel (``kernel.py``) joined with the
plant's arithmetic, so that Python is entered once per recorded sample (the digital controller)
or once per right-hand side (the oracle), never per law term.

- :func:`mujoco_to`: a MuJoCo arm under its digital controller, from t until a sample instant:
  per period ``mj_step1`` (:mod:`formation_mj.plants.capi`), q, dq and the end effector from
  MjData, (12)-(13b) and (14b) at t (:func:`kernel.at`), Y_d (:func:`chain.base_regressor`), the
  self-chosen period and the update-then-apply torque (:func:`kernel.advance`), ``ctrl``,
  ``opt.timestep = h``, ``mj_step2``.
- :func:`ideal_to`: the same on the ideal arm, one RK4 step of (1b) per period
  (:func:`chain.rk4_step`).
- :func:`closed_loop`: the right-hand side of (1b) closed by the continuous law, for the oracle's
  integrator.

Either digital loop stops early, with its flag set, at a state MuJoCo would call bad (non-finite,
or above its 1e10 limit in qpos, qvel or qacc), so the caller names the time and the robot.
"""

import hashlib
from pathlib import Path

import numba
import numpy as np

from formation_mj import chain
from formation_mj.papers.taskspace import kernel
from formation_mj.plants import capi

#: MuJoCo's mjMAXVAL: a position, velocity or acceleration beyond it is a bad state.
LIMIT = 1e10

#: Slots of a digital loop's counts: periods, periods at the floor, the shortest period the rule
#: chose [s] and when [s], and the shortest it asked for before the floor [s].
COUNTS = ("steps", "floored", "smallest", "smallest_at", "asked")


def new_counts() -> np.ndarray:
    """The counts array of a digital loop before its first period (see :data:`COUNTS`)."""
    return np.array([0.0, 0.0, np.inf, 0.0, np.inf])


@numba.njit(cache=True, error_model="numpy")
def _sane(a):
    """Every value finite and within MuJoCo's limit."""
    for v in a:  # noqa: SIM110 (a loop numba compiles without a generator)
        if not abs(v) < LIMIT:
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _period(law, t, q, dq, x, dx, gap, counts):
    """One period of the digital controller at t: (12)-(13b), Y_d, then :func:`kernel.advance`.

    ``law`` is (grid, t0, step, i, S, phi0, constants, chain, plan, theta_k, theta_d, mu); the
    adaptive states advance in place. Returns the torque u (n,) [N m] and the period h [s].
    """
    grid, t0, step, i, S, phi0, c, ch, plan, theta_k, theta_d, mu = law
    dq_r, ddq_r, dk, yk2, s = kernel.at(grid, t0, step, i, t, q, dq, x, dx, theta_k, S, phi0,
                                        c)  # (12)-(13b), (14b) # fmt: skip
    Y_d = chain.base_regressor(ch, q, dq, dq_r, ddq_r)  # Property 4
    u, h, chosen, floored, asked = kernel.advance(Y_d, s, dk, yk2, theta_k, theta_d, mu, c, plan,
                                                  gap)  # fmt: skip
    counts[0] += 1
    if chosen > 0:
        counts[1] += floored
        if chosen < counts[2]:
            counts[2], counts[3] = chosen, t
        counts[4] = min(counts[4], asked)
    return u, h


@numba.njit(cache=True, error_model="numpy")
def mujoco_to(arm, law, t, target, counts, seen):
    """A MuJoCo arm (``plants.arms.MujocoViews``) under its digital controller from t [s] until
    its state is read at ``target`` [s], where its end effector x, dx goes into ``seen`` (4,).

    Returns:
        The time reached [s], and whether the loop stopped at a bad state.
    """
    n = arm.qpos.shape[0]
    while True:
        capi.mj_step1(arm.model, arm.data)
        q, dq = arm.qpos.copy(), arm.qvel.copy()
        tip, axes, anchors, rows = arm.tip, arm.axes, arm.anchors, arm.rows
        v0 = v1 = v2 = 0.0  # sum_k dq_k axis_k x (tip - anchor_k): the site's Jacobian times dq
        for k in range(n):
            r0, r1, r2 = tip[0] - anchors[k, 0], tip[1] - anchors[k, 1], tip[2] - anchors[k, 2]
            v0 += dq[k] * (axes[k, 1] * r2 - axes[k, 2] * r1)
            v1 += dq[k] * (axes[k, 2] * r0 - axes[k, 0] * r2)
            v2 += dq[k] * (axes[k, 0] * r1 - axes[k, 1] * r0)
        x, dx = np.empty(2), np.empty(2)
        for j in range(2):
            x[j] = (rows[j, 0] * (tip[0] - arm.origin[0]) + rows[j, 1] * (tip[1] - arm.origin[1])
                    + rows[j, 2] * (tip[2] - arm.origin[2]))  # fmt: skip
            dx[j] = rows[j, 0] * v0 + rows[j, 1] * v1 + rows[j, 2] * v2
        if t >= target - 1e-12:
            seen[0], seen[1], seen[2], seen[3] = x[0], x[1], dx[0], dx[1]
            return t, False
        gap = target - t
        u, h = _period(law, t, q, dq, x, dx, gap, counts)
        for k in range(n):
            arm.ctrl[k] = u[k]
        arm.timestep[0] = h
        capi.mj_step2(arm.model, arm.data)
        t = target if h == gap else t + h
        if not (_sane(arm.qpos) and _sane(arm.qvel) and _sane(arm.qacc)):
            return t, True


@numba.njit(cache=True, error_model="numpy")
def ideal_to(arm, law, t, target, counts, seen):
    """An ideal arm (``plants.arms.IdealViews``) under its digital controller from t [s] until its
    state is read at ``target`` [s] (its end effector x, dx into ``seen`` (4,)); (1b) by one RK4
    step per period, the torque held.

    Returns:
        The time reached [s], and whether the loop stopped at a bad state.
    """
    ch = arm.chain
    while True:
        q, dq = arm.q.copy(), arm.dq.copy()
        x = chain.end_effector(ch.S, ch.links, ch.base, q)
        dx = kernel._mv(chain.jacobian(ch.S, ch.links, q), dq)
        if t >= target - 1e-12:
            seen[0], seen[1], seen[2], seen[3] = x[0], x[1], dx[0], dx[1]
            return t, False
        gap = target - t
        u, h = _period(law, t, q, dq, x, dx, gap, counts)
        q, dq = chain.rk4_step(ch, q, dq, u + arm.mu, h)
        arm.q[:], arm.dq[:] = q, dq
        t = target if h == gap else t + h
        if not (_sane(q) and _sane(dq)):
            return t, True


@numba.njit(cache=True, error_model="numpy")
def closed_loop(t, z, law, plant, mu, calls):
    """The right-hand side of (1b) closed by (12)-(14) at (t, z), z = (q, dq, theta-hat_k,
    theta-hat_d, mu-hat): (dq, ddq, (14b), (14c), (14d)).

    Args:
        law: (grid, t0, step, i, S, phi0, constants, chain) of the robot's law.
        plant: the arm's chain, its true parameters included; mu: its disturbance [N m].
        calls: (right-hand sides so far, the budget, the latest time with a finite state); past
            the budget the rates are NaN, which stops the integrator.
    """
    grid, t0, step, i, S, phi0, c, ch = law
    n, p = S.shape[0], ch.columns.shape[0]
    calls[0] += 1
    out = np.empty(z.shape[0])
    if calls[0] > calls[1]:
        out[:] = np.nan
        return out
    if _sane(z) and t > calls[2]:
        calls[2] = t
    q, dq = z[:n], z[n : 2 * n]
    theta_k, theta_d, mu_hat = z[2 * n : 3 * n], z[3 * n : 3 * n + p], z[3 * n + p :]
    x = chain.end_effector(plant.S, plant.links, plant.base, q)
    dx = kernel._mv(chain.jacobian(plant.S, plant.links, q), dq)
    dq_r, ddq_r, dk, _, s = kernel.at(grid, t0, step, i, t, q, dq, x, dx, theta_k, S, phi0, c)
    Y_d = chain.base_regressor(ch, q, dq, dq_r, ddq_r)
    u, dd, dm, _ = kernel.torque(Y_d, s, theta_d, mu_hat, c)  # (14a), (14c), (14d)
    out[:n] = dq
    out[n : 2 * n] = chain.forward_dynamics(plant, q, dq, u + mu)  # (1b)
    out[2 * n : 3 * n] = dk
    out[3 * n : 3 * n + p] = dd
    out[3 * n + p :] = dm
    return out


def _drop_stale_cache() -> None:
    """Drop numba's on-disk cache of this module when the kernels it inlines changed.

    numba keys a module's cache on that file alone, but these loops compile ``kernel.py``,
    ``chain.py`` and ``capi.py`` into themselves: without this, an edit there would keep running
    the old machine code here. The sources' hash is kept beside the cache.
    """
    sources = [Path(m.__file__) for m in (kernel, chain, capi)] + [Path(__file__)]
    stamp = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    where = getattr(getattr(closed_loop, "_cache", None), "_cache_path", None)  # numba's own
    if where is None:
        return
    folder = Path(where)
    mark = folder / f"{Path(__file__).stem}.sources"
    try:
        if mark.exists() and mark.read_text() == stamp:
            return
        for old in folder.glob(f"{Path(__file__).stem}.*.nb[ic]"):
            old.unlink(missing_ok=True)
        mark.write_text(stamp)
    except OSError:  # a read-only install: numba then keeps no cache there either
        pass


_drop_stale_cache()
