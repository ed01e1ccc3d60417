"""Seed 004's own loops: the paper's continuous-time law integrated with the plant (no hold), or
the law as each arm's own digital controller stepping the plant.

- :func:`continuous`: the plant supplies each arm's sensing and forward dynamics at any state
  (``plants.arms`` :meth:`dynamics`); LSODA integrates (1b) closed by the law with error control,
  its right-hand side one compiled call (:func:`periods.closed_loop`): the oracle.
- :func:`digital`: the plant supplies each arm as a stepper (:meth:`stepper`: read the state,
  hold a torque over h); each controller picks its own period (:class:`Timing`), so a MuJoCo arm
  runs in MuJoCo's own loop, one ``mj_step`` per period, the periods between two samples one
  compiled call (:mod:`periods`).

Either hands each arm's final state back (:meth:`place`). The plant never sees the law.
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import odeint

from formation_mj.errors import DivergenceError
from formation_mj.kinds import Progress
from formation_mj.observations import ArmObservation, columns
from formation_mj.papers.taskspace import periods
from formation_mj.papers.taskspace.law import ArmSteps, TaskspaceLaw, Timing
from formation_mj.plants.arms import ArmDynamics
from formation_mj.recording import Recording


@dataclass(frozen=True)
class Tolerance:
    """Error control of the closed-loop integrator (scipy's LSODA)."""

    rtol: float = 1e-6
    atol: float = 1e-8
    rhs_limit: float = 100_000.0  # right-hand sides per simulated second before a stall is flagged


#: LSODA's step limit per output interval (ODEPACK's mxstep): the budget of right-hand sides
#: (Tolerance.rhs_limit) is what stops a grinding solve.
MAX_STEPS = 2**31 - 1


def integrate_closed_loop(
    robot: int,
    law: TaskspaceLaw,
    arm: ArmDynamics,
    t_eval: np.ndarray,
    tolerance: Tolerance,
) -> tuple[np.ndarray, int]:
    """Integrate (1b) closed by a continuous-time law for one robot, from t_eval[0] to t_eval[-1].

    The state is (q, dq, controller states); the right-hand side is one compiled call
    (:func:`periods.closed_loop`: the plant's end effector, the law, Y_d and the arm's forward
    dynamics under u + mu). ODEPACK's LSODA (scipy's ``odeint``) switches between Adams and BDF
    steps with error control: the paper's gains make the start-up transient a matter of
    microseconds and stiff, the rest of the run smooth.

    Args:
        robot: 0-based index.
        law: the law; its controller states of ``robot`` start the adaptive part.
        arm: the plant's robot (its state at t_eval[0] and its dynamics).
        t_eval: (K,) increasing times at which the state is returned [s].
        tolerance: error control.

    Returns:
        (K, 2 n + c) states at t_eval, and the number of right-hand-side evaluations.

    Raises:
        DivergenceError: the integrator failed, the state became non-finite, or the solve spent
            ``tolerance.rhs_limit`` right-hand sides per simulated second (stalled), with the time.
    """
    z0 = np.concatenate([arm.q, arm.dq, law.controller_state(robot)])
    if len(t_eval) < 2:  # nothing to integrate
        return z0[None, :].copy(), 0
    # a run shorter than 1 s gets the budget of 1 s: the start-up transient alone takes thousands
    budget = int(tolerance.rhs_limit * max(1.0, t_eval[-1] - t_eval[0]))
    calls = np.array([0.0, budget, t_eval[0]])  # (evaluations, budget, latest finite time)
    c = law.controllers[robot]
    grid, t0, step = law.estimator_table
    args = ((grid, t0, step, robot, c.S, c.phi0, c.constants, c.arm.chain), arm.chain, arm.mu,
            calls)  # fmt: skip
    with np.errstate(all="ignore"):
        z, info = odeint(periods.closed_loop, z0, t_eval, args=args, tfirst=True,
                         rtol=tolerance.rtol, atol=tolerance.atol, mxstep=MAX_STEPS,
                         full_output=True)  # fmt: skip
    if calls[0] > budget:
        raise DivergenceError(
            f"the oracle stalled near t = {calls[2]:.6f} s, robot R{robot + 1}: {budget} "
            f"right-hand sides by then (law.rhs_limit = {tolerance.rhs_limit:g} per simulated "
            "second), LSODA grinding on a stiff state"
        )
    if info["message"] != "Integration successful." or not np.isfinite(z).all():
        said = info["message"] if info["message"] != "Integration successful." else ""
        raise DivergenceError(
            f"closed loop diverged near t = {calls[2]:.6f} s, robot R{robot + 1}: "
            f"{said or 'non-finite state'}"
        )
    return z, int(calls[0])


def _run(law: TaskspaceLaw, plant, rec: Recording, progress: Progress | None, solve) -> None:
    """The run: estimators first, then each arm by ``solve(i, t_eval) -> (K, 2 n + c) states and
    (K, 4) x, dx`` (the end effector as the plant measured it), then the signals.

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
    seen: list[np.ndarray | None] = [None] * n
    dofs = [c.arm.n for c in law.controllers]

    def one(i: int, t_eval: np.ndarray) -> None:
        states[i], seen[i] = solve(i, t_eval)
        if progress is not None:
            progress(0.9 * (i + 1) / n)

    if law.p.measured_masters:  # masters first, on the estimator grid, then Remark 8's slaves
        for i in range(m):
            one(i, grid)
        law.estimate(duration, np.array([seen[i][:, :2] for i in range(m)]).transpose(1, 0, 2))
        for i in range(m):
            states[i], seen[i] = states[i][on_grid], seen[i][on_grid]
        todo = range(m, n)
    else:
        todo = range(n)
    for i in todo:
        one(i, t)
    for k, tk in enumerate(t):
        q = tuple(states[i][k, : dofs[i]] for i in range(n))
        dq = tuple(states[i][k, dofs[i] : 2 * dofs[i]] for i in range(n))
        ends = np.array([seen[i][k] for i in range(n)])
        obs = ArmObservation(q, dq, ends[:, :2].copy(), ends[:, 2:].copy())
        _, signals = law.signals(tk, obs, [states[i][k, 2 * dofs[i] :] for i in range(n)])
        rec.write(k, {**columns(obs), "demand_ratio": np.ones(n), **signals})


def _below_floor(counts: np.ndarray, floored: float, timing: Timing) -> str:
    """The tail of a divergence's message where the self-timed rule was held at its floor in the
    window that diverged: the loop was faster there than any period the controller may take."""
    if not floored:
        return ""
    return (
        f"; its self-timed rule was held at law.step_floor = {timing.floor:g} s for "
        f"{int(floored)} periods of that window (it asked for periods down to {counts[4]:.1e} s "
        "in the run): the closed loop is faster there than the controller may sample"
    )


def _sensed(plant, i: int, z: np.ndarray, n: int) -> np.ndarray:
    """(K, 4) x, dx of robot i at the states z (K, 2 n + c), as the plant measures them."""
    return np.array([np.concatenate(plant.sense(i, row[:n], row[n : 2 * n])) for row in z])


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
        return z, _sensed(plant, i, z, d)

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
        z, seen, law.steps[i] = run_arm(i, law, plant.stepper(i), t_eval, law.timing)
        d = law.controllers[i].arm.n
        plant.place(i, z[-1, :d], z[-1, d : 2 * d], (t_eval[0], t_eval[-1]), law.steps[i].steps)
        return z, seen

    _run(law, plant, rec, progress, solve)


def run_arm(i: int, law: TaskspaceLaw, arm, t_eval: np.ndarray,
            timing: Timing) -> tuple[np.ndarray, np.ndarray, ArmSteps]:  # fmt: skip
    """Robot i under the digital controller from t_eval[0] to t_eval[-1].

    Each period: read q, dq, x, dx from the plant, evaluate (12)-(13) at t with the estimates of
    t and Y_d, then :func:`kernel.advance`: choose h, advance the adaptive states by forward Euler
    over h and only then compute the torque (14a) from them (update-then-apply, which stays stable
    where holding the torque of the old estimates does not), and hold it over h (one plant step).
    The periods land on every t_eval. The periods between two samples are one compiled call
    (:func:`periods.mujoco_to` or :func:`periods.ideal_to`); after each the plant checks the state
    (MuJoCo's own checks and warnings), so a divergence is named with its sample window.

    Args:
        arm: the plant's stepper of robot i (``plants.arms.MujocoArm`` or ``IdealArm``).
        t_eval: (K,) increasing sample times [s].

    Returns:
        (K, 2 n + c) states (q, dq, theta-hat_k, theta-hat_d, mu-hat) at t_eval, (K, 4) the end
        effector x, dx the plant measured there, and the counts.
    """
    c = law.controllers[i]
    theta_k, theta_d, mu = c.theta_k.copy(), c.theta_d.copy(), c.mu.copy()
    out = np.empty((len(t_eval), 2 * c.arm.n + len(theta_k) + len(theta_d) + len(mu)))
    plan = np.array([timing.fixed or 0.0, timing.step_max, timing.floor, timing.safety])
    grid, t0, step = law.estimator_table
    terms = (grid, t0, step, i, c.S, c.phi0, c.constants, c.arm.chain, plan, theta_k, theta_d, mu)
    views = arm.views()
    advance = periods.mujoco_to if arm.plant == "mujoco" else periods.ideal_to
    counts = periods.new_counts()
    seen = np.empty((len(t_eval), 4))
    t = float(t_eval[0])
    for k, target in enumerate(t_eval):
        floored = counts[1]
        t, bad = advance(views, terms, t, float(target), counts, seen[k])
        try:
            arm.check(t, bad)
        except DivergenceError as exc:  # say so where the rule wanted periods below its floor
            raise DivergenceError(
                f"{exc}{_below_floor(counts, counts[1] - floored, timing)}"
            ) from None
        q, dq = arm.state
        out[k] = np.concatenate([q, dq, theta_k, theta_d, mu])
    steps, floored, smallest, smallest_at, _ = counts
    return out, seen, ArmSteps(int(steps), float(smallest), float(smallest_at), int(floored))
