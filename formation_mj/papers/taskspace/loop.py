"""Seed 004's own loops: the paper's continuous-time law integrated with the plant (no hold), or
the law as each arm's own digital controller stepping the plant.

- :func:`continuous`: the plant supplies each arm's sensing and forward dynamics at any state
  (``plants.arms`` :meth:`dynamics`); LSODA integrates (1b) closed by the law with error control:
  the oracle.
- :func:`digital`: the plant supplies each arm as a stepper (:meth:`stepper`: read the state,
  hold a torque over h); each controller picks its own period (:class:`Timing`), so a MuJoCo arm
  runs in MuJoCo's own loop, one ``mj_step`` per period.

Either hands each arm's final state back (:meth:`place`). The plant never sees the law.
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from formation_mj.errors import DivergenceError
from formation_mj.kinds import Progress
from formation_mj.observations import ArmObservation, columns
from formation_mj.papers.taskspace import kernel
from formation_mj.papers.taskspace.law import ArmSteps, TaskspaceLaw, Timing
from formation_mj.plants.arms import ArmDynamics
from formation_mj.recording import Recording


@dataclass(frozen=True)
class Tolerance:
    """Error control of the closed-loop integrator (scipy's LSODA)."""

    rtol: float = 1e-6
    atol: float = 1e-8
    rhs_limit: float = 100_000.0  # right-hand sides per simulated second before a stall is flagged


class StalledError(Exception):
    """An arm's solve spent its right-hand-side budget."""


def integrate_closed_loop(
    robot: int,
    law: TaskspaceLaw,
    arm: ArmDynamics,
    t_eval: np.ndarray,
    tolerance: Tolerance,
) -> tuple[np.ndarray, int]:
    """Integrate (1b) closed by a continuous-time law for one robot, from t_eval[0] to t_eval[-1].

    The state is (q, dq, controller states); the plant senses the end effector x, dx at (q, dq)
    and gives the joint accelerations under u (its disturbance mu added). LSODA (scipy) switches
    between Adams and BDF steps with error control: the paper's gains make the start-up transient
    a matter of microseconds and stiff, the rest of the run smooth.

    Args:
        robot: 0-based index.
        law: the law; its controller states of ``robot`` start the adaptive part.
        arm: the plant's robot (its state at t_eval[0], its sensing and dynamics).
        t_eval: (K,) increasing times at which the state is returned [s].
        tolerance: error control.

    Returns:
        (K, 2 n + c) states at t_eval, and the number of right-hand-side evaluations.

    Raises:
        DivergenceError: the integrator failed, the state became non-finite, or the solve spent
            ``tolerance.rhs_limit`` right-hand sides per simulated second (stalled), with the time.
    """
    n = len(arm.q)
    z0 = np.concatenate([arm.q, arm.dq, law.controller_state(robot)])

    reached = [t_eval[0]]  # the latest time the integrator evaluated, for the error message
    # a run shorter than 1 s gets the budget of 1 s: the start-up transient alone takes thousands
    budget = int(tolerance.rhs_limit * max(1.0, t_eval[-1] - t_eval[0]))
    calls = [0]

    def rhs(tau: float, z: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] > budget:
            raise StalledError
        reached[0] = max(reached[0], tau) if np.isfinite(z).all() else reached[0]
        qq, vv = z[:n], z[n : 2 * n]
        x, dx = arm.sense(qq, vv)
        u, dc = law.rates(robot, tau, qq, vv, x, dx, z[2 * n :])
        return np.concatenate([vv, arm.accelerate(qq, vv, u), dc])

    if len(t_eval) < 2:  # nothing to integrate
        return z0[None, :].copy(), 0
    try:
        with np.errstate(all="ignore"):
            sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), z0, method="LSODA", t_eval=t_eval,
                            rtol=tolerance.rtol, atol=tolerance.atol)  # fmt: skip
    except StalledError:
        raise DivergenceError(
            f"the oracle stalled near t = {reached[0]:.6f} s, robot R{robot + 1}: {budget} "
            f"right-hand sides by then (law.rhs_limit = {tolerance.rhs_limit:g} per simulated "
            "second), LSODA grinding on a stiff state"
        ) from None
    done = sol.y.shape[1] if sol.y.ndim == 2 else 0
    bad = ~np.isfinite(sol.y).all(axis=0) if done else np.array([True])
    if not sol.success or done < len(t_eval) or bad.any():
        raise DivergenceError(
            f"closed loop diverged near t = {reached[0]:.6f} s, robot R{robot + 1}: "
            f"{sol.message if not sol.success else 'non-finite state'}"
        )
    return sol.y.T.copy(), int(sol.nfev)


def _run(law: TaskspaceLaw, plant, rec: Recording, progress: Progress | None, solve) -> None:
    """The run: estimators first, then each arm by ``solve(i, t_eval) -> (K, 2 n + c) states``,
    then the signals.

    The estimators take nothing from the arms (Remark 6), so they run over the whole run first;
    masters are solved before slaves, and under Remark 8 the slaves' estimators are run again
    with the masters' measured end effectors at every estimator step. Signals are evaluated at
    the recording's instants from the solutions.
    """
    t = rec.t
    duration = t[-1] + law.period if len(t) else 0.0
    estimates = (duration / law.estimator_step + 1) * law.n * 6 * 8  # (K + 1, 3, N, 2) floats
    rec.reserve(estimates, "law.estimator_step")
    grid = law.estimate(duration)
    n, m = law.n, law.m
    on_grid = np.rint(t / law.estimator_step).astype(int)  # sample instants on the estimator grid
    states: list[np.ndarray | None] = [None] * n
    dofs = [c.arm.n for c in law.controllers]

    def one(i: int, t_eval: np.ndarray) -> np.ndarray:
        z = solve(i, t_eval)
        if progress is not None:
            progress(0.9 * (i + 1) / n)
        return z

    if law.p.measured_masters:  # masters first, on the estimator grid, then Remark 8's slaves
        for i in range(m):
            states[i] = one(i, grid)
        x_m = np.array(
            [[plant.sense(i, z[: dofs[i]], z[dofs[i] : 2 * dofs[i]])[0] for z in states[i]]
             for i in range(m)]
        ).transpose(1, 0, 2)  # fmt: skip
        law.estimate(duration, x_m)
        for i in range(m):
            states[i] = states[i][on_grid]
        todo = range(m, n)
    else:
        todo = range(n)
    for i in todo:
        states[i] = one(i, t)
    for k, tk in enumerate(t):
        q = tuple(states[i][k, : dofs[i]] for i in range(n))
        dq = tuple(states[i][k, dofs[i] : 2 * dofs[i]] for i in range(n))
        sensed = [plant.sense(i, q[i], dq[i]) for i in range(n)]
        obs = ArmObservation(
            q, dq, np.array([x for x, _ in sensed]), np.array([v for _, v in sensed])
        )
        _, signals = law.signals(tk, obs, [states[i][k, 2 * dofs[i] :] for i in range(n)])
        rec.write(k, {**columns(obs), "demand_ratio": np.ones(n), **signals})


def continuous(law: TaskspaceLaw, plant, rec: Recording, progress: Progress | None) -> None:
    """The paper's continuous-time law: each arm in one adaptive solve (LSODA) with the plant's
    dynamics (:func:`integrate_closed_loop`).

    Args:
        law: the law, built with ``controller = "continuous"``.
        plant: an arm plant (``plants.arms``): ``dynamics``, ``place`` and ``sense``.
        rec: the recording, one row per control instant.
        progress: called with the completed fraction.
    """
    tol = Tolerance(law.p.rtol, law.p.atol, law.p.rhs_limit)

    def solve(i: int, t_eval: np.ndarray) -> np.ndarray:
        z, evaluations = integrate_closed_loop(i, law, plant.dynamics(i), t_eval, tol)
        d = law.controllers[i].arm.n
        plant.place(i, z[-1, :d], z[-1, d : 2 * d], (t_eval[0], t_eval[-1]), evaluations)
        return z

    _run(law, plant, rec, progress, solve)


def digital(law: TaskspaceLaw, plant, rec: Recording, progress: Progress | None) -> None:
    """The law as each arm's own digital controller, the plant stepped once per period
    (:func:`run_arm`): MuJoCo's loop on the ``mujoco`` plant, RK4 of (1b) on the ``ideal`` one.

    The law's counts (:meth:`TaskspaceLaw.summary`) gain each robot's periods, the shortest and
    when it occurred, and the periods taken at the floor.

    Args:
        law: the law; its ``timing`` says how each controller picks its period.
        plant: an arm plant (``plants.arms``): ``stepper``, ``place`` and ``sense``.
        rec: the recording, one row per control instant.
        progress: called with the completed fraction.
    """
    law.steps = [ArmSteps() for _ in range(law.n)]

    def solve(i: int, t_eval: np.ndarray) -> np.ndarray:
        z, law.steps[i] = run_arm(i, law, plant.stepper(i), t_eval, law.timing)
        d = law.controllers[i].arm.n
        plant.place(i, z[-1, :d], z[-1, d : 2 * d], (t_eval[0], t_eval[-1]), law.steps[i].steps)
        return z

    _run(law, plant, rec, progress, solve)


def run_arm(i: int, law: TaskspaceLaw, arm, t_eval: np.ndarray,
            timing: Timing) -> tuple[np.ndarray, ArmSteps]:  # fmt: skip
    """Robot i under the digital controller from t_eval[0] to t_eval[-1].

    Each period: read q, dq, x, dx from the plant, evaluate (12)-(13) at t with the estimates of
    t (:func:`kernel.reference`) and Y_d (Pinocchio), then :func:`kernel.advance`: choose h,
    advance the adaptive states by forward Euler over h and only then compute the torque (14a)
    from them (update-then-apply, which stays stable where holding the torque of the old
    estimates does not), and hold it over h (one plant step). The periods land on every t_eval.

    Args:
        arm: the plant's stepper of robot i (``read() -> q, dq, x, dx``, ``step(u, h, t)``).
        t_eval: (K,) increasing sample times [s].

    Returns:
        (K, 2 n + c) states (q, dq, theta-hat_k, theta-hat_d, mu-hat) at t_eval, and the counts.
    """
    c = law.controllers[i]
    theta_k, theta_d, mu = c.theta_k.copy(), c.theta_d.copy(), c.mu.copy()
    out = np.empty((len(t_eval), 2 * c.arm.n + len(theta_k) + len(theta_d) + len(mu)))
    done = ArmSteps()
    plan = np.array([timing.fixed or 0.0, timing.step_max, timing.floor, timing.safety])
    S, phi0, consts, regressor = c.S, c.phi0, c.constants, c.arm.regressor
    grid, t0, step = law.estimator_table
    t, k, end = float(t_eval[0]), 0, len(t_eval)
    while True:
        q, dq, x, dx = arm.read()
        if t >= t_eval[k] - 1e-12:
            out[k] = np.concatenate([q, dq, theta_k, theta_d, mu])
            k += 1
            if k == end:
                break
        dq_r, ddq_r, dk, yk2, s = kernel.at(grid, t0, step, i, t, q, dq, x, dx, theta_k, S,
                                            phi0, consts)  # (12)-(13b), (14b) # fmt: skip
        Y_d = regressor(q, dq, dq_r, ddq_r)  # Pinocchio
        gap = t_eval[k] - t
        u, h, chosen, floored = kernel.advance(
            Y_d, s, dk, yk2, theta_k, theta_d, mu, consts, plan, gap
        )
        if chosen:
            done.floored += floored
            if chosen < done.smallest:
                done.smallest, done.smallest_at = chosen, t
        arm.step(u, h, t)
        t = float(t_eval[k]) if h == gap else t + h
        done.steps += 1
    return out, done
