"""Seed 004: fully distributed task-space formation tracking of heterogeneous arms (Yao, Ding and Ge),
masters behind a virtual leader, slaves behind the masters.

Information structure (Assumptions 1-2): master i hears the virtual leader x_0(t) (weight b_i) and its
master neighbours' estimates; slave i hears its neighbours' estimates (masters' and slaves'), or under
Remark 8 the masters' measured end effectors. No robot knows the graph, the bounds of x_0's
derivatives or of the disturbances: the gains beta adapt, (10) and (19).

Two layers per robot, as in Fig. 1 and Remark 9:

- :class:`SlidingModeEstimators`: the estimators (9)-(10) of the masters and (18)-(19) of the slaves,
  three per robot (position, velocity, acceleration), each a first-order consensus driven by sgn of
  its own consensus error. Reading of (9): the states are x-hat, v-hat (the paper's "x-hat dot") and
  a-hat ("x-hat double dot"); v-hat is driven by sgn of sigma-dot := sum_j w_ij (v-hat_i - v-hat_j) +
  b_i (v-hat_i - dx_0/dt), exactly the form the paper writes out for the comparison law (25).
- :class:`ArmController`: the reference velocity (12), sliding vector and reference acceleration (13),
  control (14a) and the adaptation (14b)-(14d) of one arm; the slaves' (20)-(21) are the same with
  alpha_2. The baseline of Example 2 is (24): constant-gain estimators (25) and a K_mu sgn(s) term in
  place of the disturbance observer.

Realisation (the paper is continuous-time). The estimators take nothing from the arms (Remark 6),
so they are stepped on their own grid (``estimator_step``), either

- ``implicit`` (the scenarios): backward Euler of the differential inclusion x-hat' = -beta Sgn(sigma)
  with Sgn set-valued and every robot's neighbours at the end of the step too (Acary and Brogliato,
  Syst. Control Lett. 59 (2010) 284). On the sliding surface its solution is the consensus itself
  (x-hat_i = x_0 + delta_i, x-hat*_i = eta_i + sum_j gamma_j x-hat_j); off it, every move is clipped
  to h beta_i and the masters, then the slaves, are solved by projected Jacobi sweeps. It reaches
  the surface in finitely many steps and stays there without numerical chattering, and the gains
  of (10) stop growing there; or
- ``explicit``: forward Euler of x-hat' = -beta sgn(sigma), which chatters with amplitude about
  beta h d_i (h the step, d_i the in-degree), while the gains of (10) grow with the chattering
  (beta' ~ Gamma (beta h d_i)^2) and escape at coarse steps.

The arm law's arithmetic is compiled (``kernel.py``), Y_d too (``formation_mj.chain``, from the
structure Pinocchio gives once per arm, checked against Pinocchio). This paper's own
loops (``loop.py``) either integrate each arm closed by :meth:`TaskspaceLaw.rates` (``continuous``,
the paper's law, the estimates interpolated between estimator steps), or run it as each arm's
digital controller (``digital``: (14b)-(14d) advanced by forward Euler over a period the
controller picks, :class:`Timing`, then the torque held over it).

Remark 8 redefines epsilon_i only: the slaves' position layer compares with the masters' measured
x_j; their velocity and acceleration layers keep (18).

Units: positions [m], velocities [m/s], angles [rad], torques [N m], times [s].
"""

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from formation_mj import chain
from formation_mj.graph import containment_weights
from formation_mj.kinds import Law
from formation_mj.leaders import CircularOrbit
from formation_mj.observations import ArmObservation
from formation_mj.papers.taskspace import kernel

if TYPE_CHECKING:  # the law reads an arm's structure through this interface, never the plant
    from formation_mj.dynamics import ArmModel


class SlidingModeEstimators:
    """Estimators (9)-(10) (masters) and (18)-(19) (slaves) of every robot, vectorised.

    Robots are 0-based, masters first. ``adjacency[i, j] = w_ij`` > 0 when robot i hears robot j.

    Attributes:
        x, v, a: (N, 2) the estimates x-hat_i, v-hat_i, a-hat_i [m, m/s, m/s^2].
        beta: (N, 3) the gains (beta_1, beta_2, beta_3) of masters, (beta_4, beta_5, beta_6) of
            slaves.
        residual: (N, 3, 2) sigma_i (masters) or epsilon_i (slaves) of each layer, at the last step.
    """

    def __init__(
        self,
        adjacency: np.ndarray,
        pinning: np.ndarray,
        offsets: np.ndarray,
        gamma: np.ndarray | None,
        beta0: np.ndarray,
        scheme: str = "implicit",
        measured_masters: bool = False,
    ) -> None:
        """Set the graph and the initial state (estimates zero, as in §4).

        Args:
            adjacency: (N, N) weights w_ij among robots (masters first); masters hear no slaves.
            pinning: (m,) b_i of the masters (m = number of masters).
            offsets: (N, 2) delta_i of masters, eta_i of slaves [m].
            gamma: (3,) Gamma of (10)/(19) per layer (times I_2); None for the constant gains of
                (25) (no adaptation).
            beta0: (N, 3) initial gains.
            scheme: ``implicit`` or ``explicit`` (see the module doc).
            measured_masters: Remark 8: slaves compare with the masters' measured x_j (and dx_j in
                the velocity layer) instead of their estimates.
        """
        self.m = len(pinning)
        self.n = len(adjacency)
        self.b = np.asarray(pinning, dtype=float)
        self.offsets = np.asarray(offsets, dtype=float)
        self.gamma = None if gamma is None else np.asarray(gamma, dtype=float)
        self.beta = np.array(beta0, dtype=float)
        self.scheme = scheme
        self.measured_masters = measured_masters
        self.layers = np.zeros((3, self.n, 2))  # x-hat, v-hat, a-hat: kernel.estimator_steps's
        self.x, self.v, self.a = self.layers  # views, advanced in place
        self.residual = np.zeros((self.n, 3, 2))
        self.clipped_steps = 0  # implicit steps off the sliding surface (projected Jacobi)
        self.unconverged_steps = 0  # of those, blocks the sweeps left unconverged
        self.set_adjacency(adjacency)

    def set_adjacency(self, adjacency: np.ndarray) -> None:
        """Change the weights w_ij (Corollary 2: time-varying topologies)."""
        w = np.asarray(adjacency, dtype=float)
        self.w = w
        self.degree = w.sum(axis=1)
        self.degree[: self.m] += self.b  # d_i of sigma_i includes the leader's b_i
        if (self.degree <= 0).any():
            raise ValueError("every robot needs a neighbour")
        lap = np.diag(self.degree) - w  # (6) with the pinning on the masters' diagonal
        self._pin_gain = np.linalg.solve(lap[: self.m, : self.m], self.b)  # (L1 + B)^-1 B 1
        self.gamma_weights = containment_weights(w, self.m)  # -L3^-1 L2

    def run(
        self,
        t: float,
        h: float,
        steps: int,
        leader: CircularOrbit,
        x_meas: np.ndarray | None = None,
        first: int = 0,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance every estimator ``steps`` steps of h, steps ``first`` .. ``first + steps - 1``
        of a grid from t (t_k = t + k h; ``kernel.estimator_steps``).

        Args:
            leader: x_0(t) and its derivatives, known to the masters (Assumption 1).
            x_meas: (steps + 1, m, 2) masters' measured end effectors at every t_k, for Remark
                8's slaves (the paper redefines only epsilon_i, the position layer; the other
                layers keep (18)); the implicit step compares with them at t_k + h.

        Returns:
            The estimates (steps + 1, 3, N, 2) and gains (steps + 1, N, 3) at every t_k (the last
            row the state after the last step), and (steps + 1, N) whether each robot is on its
            sliding surfaces there (every residual within 1e-9 of the scale of x-hat).
        """
        starts = [t + (first + k) * h for k in range(steps)]
        now = np.array([leader(tk) for tk in starts]).reshape(steps, 3, 2)
        end = np.array([leader(tk + h) for tk in starts]).reshape(steps, 3, 2)
        measured = x_meas is not None and self.measured_masters
        if not measured:
            x_meas = np.zeros((steps + 1, self.m, 2))
        grid = np.empty((steps + 1, 3, self.n, 2))
        betas = np.empty((steps + 1, self.n, 3))
        surface = np.zeros((steps + 1, self.n), bool)
        counts = np.zeros(2, dtype=np.int64)
        adapt = self.gamma is not None
        kernel.estimator_steps(
            t, h, steps, self.layers, self.beta, self.residual, self.w, self.degree, self.b,
            self._pin_gain, self.gamma_weights, self.offsets,
            self.gamma if adapt else np.zeros(3), adapt, self.scheme == "implicit", now, end,
            np.ascontiguousarray(x_meas, dtype=float), measured, grid, betas, surface, counts,
        )  # fmt: skip
        self.clipped_steps += int(counts[0])
        self.unconverged_steps += int(counts[1])
        return grid, betas, surface

    def step(
        self,
        t: float,
        h: float,
        leader: CircularOrbit,
        x_meas: np.ndarray | None = None,
        x_next: np.ndarray | None = None,
    ) -> None:
        """Advance every estimator by one step, from t to t + h (:meth:`run`; ``x_next``: the
        masters' measurements at t + h, None: x_meas held, as a digital controller holds its
        last sample)."""
        if x_meas is not None:
            x_meas = np.stack([x_meas, x_meas if x_next is None else x_next])
        self.run(t, h, 1, leader, x_meas)


@dataclass
class ArmController:
    """Law (12)-(14) (masters) or (20)-(21) (slaves) of one arm, or the baseline (24).

    Attributes:
        arm: the arm's model; only its kinematic structure (link directions, Pinocchio) and its
            regressor Y_d are used, never its true parameters.
        alpha: alpha_1 (masters) or alpha_2 (slaves) of (12), (20a) [1/s].
        K: K_i of (14a), times I [N m s/rad].
        gamma_k, gamma_d, gamma_mu: Gamma_ki, Gamma_di, Gamma_mui of (14b)-(14d), times I.
        theta_k: (n,) kinematic estimates theta-hat_k (link lengths [m]).
        theta_d: (p,) dynamic estimates theta-hat_d.
        mu: (n,) disturbance estimate mu-hat [N m].
        redundancy_gain: kappa of lambda_i = [0; kappa (q_target - q_i2); 0] (3-link arms).
        redundancy_target: q_target [rad] (see :func:`nearest_target`).
        k_mu: K_mu of the baseline (24) (0: the paper's law (14) with the observer (14d)).
        boundary_layer: phi > 0 realises sgn(s) of (24) as sat(s / phi), so that an integrator
            with error control can follow it; 0 is the paper's sgn.
        regressor_rates: ``reference`` Y_k(q, dq_r) of (14b), or ``measured`` Y_k(q, dq) of
            Corollary 1.
        jdot_adaptation: whether dJ-hat/dt in (13b) includes theta-hat_k' (exact differentiation
            of J-hat(q, theta-hat_k(t))), or only the motion of q.
    """

    arm: "ArmModel"
    alpha: float
    K: float
    gamma_k: float
    gamma_d: float
    gamma_mu: float
    theta_k: np.ndarray
    redundancy_gain: float = 0.0
    redundancy_target: float = math.pi / 3
    k_mu: float = 0.0
    boundary_layer: float = 0.0
    regressor_rates: str = "reference"
    jdot_adaptation: bool = True
    theta_k_bounds: tuple[float, float] | None = None
    theta_d: np.ndarray = field(default=None)  # type: ignore[assignment]
    mu: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = self.arm.n
        self.theta_k = np.array(self.theta_k, dtype=float)
        if self.theta_d is None:
            self.theta_d = np.zeros(len(self.arm.columns))  # theta-hat_d(0) = 0, §4
        if self.mu is None:
            self.mu = np.zeros(n)  # mu-hat(0) = 0
        # the compiled law's arguments: S (joint rates -> link rates), phi0 (link angles at q = 0)
        # and the constants array (writable copies: numba dispatches faster)
        self.S = np.array(self.arm.link_rates)
        self.phi0 = np.array(self.arm.link_angles0)
        self.constants = kernel.constants(
            {name: getattr(self, name) for name in (
                "alpha", "redundancy_gain", "redundancy_target", "gamma_k", "regressor_rates",
                "jdot_adaptation", "theta_k_bounds", "K", "gamma_d", "gamma_mu", "k_mu",
                "boundary_layer")}
        )  # fmt: skip

    def reference(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        x: np.ndarray,
        dx: np.ndarray,
        xh: np.ndarray,
        vh: np.ndarray,
        ah: np.ndarray,
        theta_k: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference velocity (12), its exact derivative (13b) and the kinematic rate (14b)
        (:func:`kernel.reference`).

        Returns:
            dq_r (n,) [rad/s], ddq_r (n,) [rad/s^2] and theta-hat_k' (n,) [m/s].
        """
        dq_r, ddq_r, dtheta_k, _ = kernel.reference(
            q, dq, x, dx, xh, vh, ah, theta_k, self.S, self.phi0, self.constants
        )
        return dq_r, ddq_r, dtheta_k

    def evaluate(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        x: np.ndarray,
        dx: np.ndarray,
        xh: np.ndarray,
        vh: np.ndarray,
        ah: np.ndarray,
        theta_k: np.ndarray,
        theta_d: np.ndarray,
        mu: np.ndarray,
    ) -> tuple[np.ndarray, ...]:
        """The law at one instant, with the regressors' sizes that bound a digital period.

        Returns:
            u, s, theta-hat_k', theta-hat_d', mu-hat' as :meth:`rates`, the regressor Y_d, and
            ||Y_k||_F^2, ||Y_d||_F^2 of the regressors in (14b) and (14c).
        """
        dq_r, ddq_r, dtheta_k, yk2 = kernel.reference(
            q, dq, x, dx, xh, vh, ah, theta_k, self.S, self.phi0, self.constants
        )
        s = dq - dq_r  # (13a)
        Y_d = chain.base_regressor(self.arm.chain, q, dq, dq_r, ddq_r)  # Y_d of (14a), Property 4
        u, dtheta_d, dmu, yd2 = kernel.torque(Y_d, s, theta_d, mu, self.constants)
        return u, s, dtheta_k, dtheta_d, dmu, Y_d, yk2, yd2

    def rates(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        x: np.ndarray,
        dx: np.ndarray,
        xh: np.ndarray,
        vh: np.ndarray,
        ah: np.ndarray,
        theta_k: np.ndarray,
        theta_d: np.ndarray,
        mu: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The law at one instant: torque and the rates of the adaptive states.

        Args:
            q, dq: (n,) joint angles [rad] and rates [rad/s].
            x, dx: (2,) end effector [m] and its velocity [m/s] (measured).
            xh, vh, ah: (2,) this robot's estimates x-hat, v-hat, a-hat.
            theta_k, theta_d, mu: the adaptive states theta-hat_k, theta-hat_d, mu-hat.

        Returns:
            u (n,) joint torques [N m], s (n,) the sliding vector (13a) [rad/s], and the rates of
            theta-hat_k, theta-hat_d and mu-hat.
        """
        return self.evaluate(q, dq, x, dx, xh, vh, ah, theta_k, theta_d, mu)[:5]


def nearest_target(target: float, q0: float) -> float:
    """The representative of ``target`` + 2 pi k nearest the joint's initial angle q0 [rad].

    A hinge without limits has one posture at q and q + 2 pi. lambda_i = 0.9 (pi/3 - q_i2) with
    the raw angle drags an arm that starts at q_i2 = 6 rad (robot 6 of §4) through the folded
    singularity q_i2 = pi; wrapping q_i2 instead makes lambda_i jump where q_i2 crosses pi (and
    with it dq_r, s and V_1). The nearest representative is fixed once, so lambda_i stays smooth.
    """
    return target + 2 * math.pi * round((q0 - target) / (2 * math.pi))


def formation_targets(
    x: np.ndarray, x0: np.ndarray, offsets: np.ndarray, gamma: np.ndarray
) -> np.ndarray:
    """(N, 2) where each robot should be: x_0 + delta_i (masters, (7)) and eta_i + sum_j gamma_j x_j
    (slaves, (8)), from the masters' actual positions x [m]."""
    m = gamma.shape[1]
    target = np.empty_like(offsets)
    target[:m] = x0 + offsets[:m]
    target[m:] = offsets[m:] + gamma @ x[:m]
    return target


@dataclass(frozen=True)
class Timing:
    """How a digital controller picks its period h_k (:func:`run_arm`).

    Attributes:
        fixed: a fixed period [s]; None: the controller's own period,
            h_k = min(step_max, safety K / (Gamma_d ||Y_d||_F^2), safety 2 alpha / (Gamma_k ||Y_k||_F^2)),
            the forward-Euler limits of the s-theta-hat_d loop (14a), (14c) and of the
            x-tilde-theta-hat_k loop (14b) at the current regressors.
        step_max: the longest self-chosen period [s].
        floor: the shortest self-chosen period [s]: a step the rule wants shorter is taken at the
            floor and counted (``floored``), so a collapsing period is flagged, not ground through.
        safety: the fraction of the stability limits taken.
    """

    fixed: float | None
    step_max: float
    floor: float
    safety: float


@dataclass
class ArmSteps:
    """What one arm's digital controller did over a run.

    Attributes:
        steps: controller periods (one MuJoCo or RK4 step each).
        smallest: the shortest period the rule chose [s], and when (``smallest_at``) [s].
        floored: periods the rule wanted below the floor.
    """

    steps: int = 0
    smallest: float = math.inf
    smallest_at: float = 0.0
    floored: int = 0


@dataclass(frozen=True)
class TaskspaceParams:
    """Everything the law of one run needs, 0-based, masters first.

    Attributes:
        arms: N arm models (the law uses their kinematic structure and regressors only).
        masters: m.
        adjacency: (N, N) w_ij among robots; pinning: (m,) b_i.
        offsets: (N, 2) delta_i (masters), eta_i (slaves) [m].
        leader: x_0(t).
        alpha: (N,) alpha_1 (masters) or alpha_2 (slaves) [1/s].
        gamma_beta: (3,) Gamma of (10)/(19) per layer; None for the constant gains of (25).
        beta0: (N, 3) initial (or constant) gains.
        controllers: keyword arguments of :class:`ArmController` per robot.
        scheme: estimator discretisation; estimator_step: its step [s].
        measured_masters: Remark 8.
        failure: (master, time) after which that master sends nothing; None for none.
        continuous: the law is integrated with the plant (the paper's continuous-time law), or
            runs as each arm's digital controller.
        timing: how a digital controller picks its period.
        rtol, atol: error control of the closed-loop integrator.
        rhs_limit: right-hand sides per simulated second an arm's solve may take.
    """

    arms: tuple["ArmModel", ...]
    masters: int
    adjacency: np.ndarray
    pinning: np.ndarray
    offsets: np.ndarray
    leader: CircularOrbit
    alpha: np.ndarray
    gamma_beta: np.ndarray | None
    beta0: np.ndarray
    controllers: tuple[dict, ...]
    scheme: str
    estimator_step: float
    measured_masters: bool
    failure: tuple[int, float] | None
    continuous: bool
    timing: Timing
    rtol: float
    atol: float
    rhs_limit: float


def without_master(adjacency: np.ndarray, master: int) -> np.ndarray:
    """The weights once ``master`` (0-based) sends nothing: its out-edges dropped (Corollary 2)."""
    w = np.array(adjacency, dtype=float)
    w[:, master] = 0.0
    return w


def _padded(values, width: int) -> np.ndarray:
    """(N, width) rows of per-robot vectors, NaN beyond each robot's length."""
    out = np.full((len(values), width), np.nan)
    for i, v in enumerate(values):
        out[i, : len(v)] = v
    return out


class TaskspaceLaw(Law):
    """The estimators and the N arm controllers of seed 004, one law for the team.

    The estimators have no feedback from the arms (Remark 6), so :meth:`estimate` runs them over
    the whole run first and keeps every value; a loop then runs each arm, masters before slaves
    (under Remark 8 the slaves' estimators are run again with the masters' measured end
    effectors), reading the estimates at any t (:meth:`_estimates`): integrated with (1b) closed by
    :meth:`rates`, or as a digital controller through :meth:`ArmController.evaluate`.
    """

    command = "torque"

    def __init__(self, p: TaskspaceParams, period: float) -> None:
        self.p = p
        self.period = period
        self.n = len(p.arms)
        self.m = p.masters
        self.continuous = p.continuous
        self.substeps = max(1, round(period / p.estimator_step))
        self.estimator_step = period / self.substeps  # [s]
        self.controllers = [
            ArmController(arm, **kw) for arm, kw in zip(p.arms, p.controllers, strict=True)
        ]
        self.initial_state = [self.controller_state(i) for i in range(self.n)]
        self._reset_estimators()
        self.width_q = max(arm.n for arm in p.arms)
        self.width_d = max(len(arm.columns) for arm in p.arms)
        self.gamma_before = self.estimators.gamma_weights
        self.gamma_after = (
            None
            if p.failure is None
            else containment_weights(without_master(p.adjacency, p.failure[0]), p.masters)
        )
        self.constants = {"estimator_step_s": self.estimator_step}
        self.timing = p.timing
        self.steps: list[ArmSteps] | None = None  # set by the digital loop

    def _reset_estimators(self) -> None:
        p = self.p
        self.estimators = SlidingModeEstimators(
            p.adjacency, p.pinning, p.offsets, p.gamma_beta, p.beta0, p.scheme, p.measured_masters
        )
        self.failed = False
        self._grid = np.zeros((2, 3, self.n, 2))  # estimates on the estimator grid
        self._beta = np.zeros((2, self.n, 3))
        self._surface = np.zeros((2, self.n), bool)
        self._t0 = 0.0

    def gamma(self, t: float) -> np.ndarray:
        """(n - m, m) gamma = -L3^-1 L2 of the graph in force at t (Lemma 1)."""
        if self.gamma_after is not None and t >= self.p.failure[1] - 1e-12:
            return self.gamma_after
        return self.gamma_before

    def summary(self) -> dict[str, object]:
        """Counts of the run: implicit estimator steps off the sliding surface and, under the
        digital controller, each robot's periods (R1 first), the shortest the rule chose [s] and
        when [s], and the periods taken at the floor."""
        counts: dict[str, object] = {
            "clipped_estimator_steps": self.estimators.clipped_steps,
            "unconverged_estimator_steps": self.estimators.unconverged_steps,
        }
        if self.steps is not None:
            counts |= {
                "controller_periods": [a.steps for a in self.steps],
                "shortest_period_s": [
                    None if a.steps == 0 or math.isinf(a.smallest) else a.smallest
                    for a in self.steps
                ],
                "shortest_period_at_s": [a.smallest_at for a in self.steps],
                "floored_periods": [a.floored for a in self.steps],
            }
        return counts

    # ------------------------------------------------------------------ estimators

    def _advance_estimators(self, t: float, steps: int, x_meas: np.ndarray | None) -> None:
        """Run the estimators ``steps`` estimator steps from t, keeping every value; a master's
        failure (Corollary 2) changes the graph at the first step at or after its time.

        Args:
            x_meas: (steps + 1, m, 2) masters' measured end effectors at every step, for
                Remark 8; None otherwise.
        """
        p, est, h = self.p, self.estimators, self.estimator_step
        switch = steps
        if p.failure is not None and not self.failed:
            switch = next((k for k in range(steps) if t + k * h >= p.failure[1] - 1e-12), steps)
        parts = []
        for first, last in ((0, switch), (switch, steps)):
            if first == last and parts:
                continue
            if first == switch and switch < steps:
                est.set_adjacency(without_master(p.adjacency, p.failure[0]))  # Corollary 2
                self.failed = True
            meas = None if x_meas is None else x_meas[first : last + 1]
            parts.append(est.run(t + first * h, h, last - first, p.leader, meas))
        if len(parts) == 2:  # the first part's last row is the second's first: kept once
            (g0, b0, s0), (g1, b1, s1) = parts
            if len(g0) > 1:
                s0[-1] = s0[-2]
            grid, beta, surface = (
                np.concatenate([x[:-1], y]) for x, y in ((g0, g1), (b0, b1), (s0, s1))
            )
            surface[len(g0) - 1] = s1[0]
        else:
            grid, beta, surface = parts[0]
        self._grid, self._beta, self._surface, self._t0 = grid, beta, surface, t

    def estimate(self, duration: float, x_masters: np.ndarray | None = None) -> np.ndarray:
        """Run the estimators over [0, duration] from their initial state (continuous mode).

        Args:
            duration: run length [s], a whole number of estimator steps.
            x_masters: (K + 1, m, 2) masters' measured end effectors at every estimator step,
                for Remark 8's slaves; None for (18).

        Returns:
            (K + 1,) the estimator grid times [s].
        """
        steps = round(duration / self.estimator_step)
        self._reset_estimators()
        self._advance_estimators(0.0, steps, x_masters)
        return np.arange(steps + 1) * self.estimator_step

    @property
    def estimator_table(self) -> tuple[np.ndarray, float, float]:
        """The estimates as the compiled law reads them (:func:`kernel.estimates`): the grid
        (2, 3, N, 2) of the current estimator step and the next, its start t0 [s] and step [s]."""
        return self._grid, self._t0, self.estimator_step

    def _estimates(self, i: int, t: float) -> np.ndarray:
        """(3, 2) x-hat, v-hat, a-hat of robot i at t between estimator steps
        (:func:`kernel.estimates`: cubic Hermite in x-hat and v-hat with slopes v-hat and a-hat,
        so that on the sliding surfaces, where x-hat' = v-hat and v-hat' = a-hat, (13b) stays the
        derivative of (12) between steps; linear pieces would break it by about h |d2x_0/dt2|)."""
        return kernel.estimates(self._grid, self._t0, self.estimator_step, i, t)

    # ------------------------------------------------------------------ signals

    def signals(
        self, t: float, obs: ArmObservation, states: list[np.ndarray]
    ) -> tuple[list[np.ndarray], dict[str, np.ndarray]]:
        """Torques and the recorded signals at t (t on the estimator grid).

        Returns:
            Torques u_i at t, and ``x_hat``, ``x_tilde``, ``x_tilde_dot`` (N, 2), ``formation_error``
            (N,) ||x_i - target_i|| [m], ``estimate_error`` (N,) the estimators' own formation error
            [m], ``on_surface`` (N,) every layer at its consensus (sigma = 0), ``beta`` (N, 3),
            ``q``, ``dq``, ``s``, ``theta_k``, ``mu_hat``, ``torque`` (N, n_max) and ``theta_d``
            (N, p_max), NaN-padded.
        """
        k = round((t - self._t0) / self.estimator_step)
        xh, vh, ah = self._grid[k]
        gamma = self.gamma(t)
        x0 = self.p.leader(t)[0]
        torques, slides, parts = [], [], []
        for i, c in enumerate(self.controllers):
            n, pd = c.arm.n, len(c.theta_d)
            z = states[i]
            u, s, *_ = c.rates(
                obs.q[i], obs.dq[i], obs.x[i], obs.dx[i], xh[i], vh[i], ah[i],
                z[:n], z[n : n + pd], z[n + pd :],
            )  # fmt: skip
            torques.append(u)
            slides.append(s)
            parts.append((z[:n], z[n : n + pd], z[n + pd :]))
        signals = {
            "x_hat": xh.copy(),
            "x_tilde": obs.x - xh,
            "x_tilde_dot": obs.dx - vh,
            "formation_error": np.linalg.norm(
                obs.x - formation_targets(obs.x, x0, self.p.offsets, gamma), axis=1
            ),
            "estimate_error": np.linalg.norm(
                xh - formation_targets(xh, x0, self.p.offsets, gamma), axis=1
            ),
            "on_surface": self._surface[k].copy(),
            "beta": self._beta[k].copy(),
            "q": _padded(obs.q, self.width_q),
            "dq": _padded(obs.dq, self.width_q),
            "s": _padded(slides, self.width_q),
            "torque": _padded(torques, self.width_q),
            "theta_k": _padded([a for a, _, _ in parts], self.width_q),
            "theta_d": _padded([b for _, b, _ in parts], self.width_d),
            "mu_hat": _padded([c for _, _, c in parts], self.width_q),
        }
        return torques, signals

    # ------------------------------------------------------------------ continuous feedback

    def controller_state(self, i: int) -> np.ndarray:
        """(theta-hat_k, theta-hat_d, mu-hat) of robot i, stacked."""
        c = self.controllers[i]
        return np.concatenate([c.theta_k, c.theta_d, c.mu])

    def set_controller_state(self, i: int, state: np.ndarray) -> None:
        """Unstack the adaptive states of robot i."""
        c = self.controllers[i]
        n, p = c.arm.n, len(c.theta_d)
        c.theta_k, c.theta_d, c.mu = (
            state[:n].copy(),
            state[n : n + p].copy(),
            state[n + p :].copy(),
        )

    def rates(
        self,
        i: int,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        x: np.ndarray,
        dx: np.ndarray,
        state: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torque (14a) and the rates (14b)-(14d) of robot i at time t, for the integrator."""
        c = self.controllers[i]
        n, p = c.arm.n, len(c.theta_d)
        xh, vh, ah = self._estimates(i, t)
        u, _, dk, dd, dm = c.rates(
            q, dq, x, dx, xh, vh, ah, state[:n], state[n : n + p], state[n + p :]
        )
        return u, np.concatenate([dk, dd, dm])
