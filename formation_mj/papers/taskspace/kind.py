"""Seed 004 as a PaperKind: the law built from the ``[law]`` table, and its continuous loop."""

import numpy as np

from formation_mj.kinds import PaperKind
from formation_mj.papers.taskspace import hypotheses, metrics, report
from formation_mj.papers.taskspace.config import TaskspaceConfig
from formation_mj.papers.taskspace.law import TaskspaceLaw, TaskspaceParams, Timing, nearest_target
from formation_mj.schema import Robots


def params(law: TaskspaceConfig, robots: Robots) -> TaskspaceParams:
    """Seed 004's law from the validated tables (1-based there, 0-based here)."""
    from formation_mj.dynamics import arm_model  # Pinocchio: imported when an arm is built

    n, m = robots.n, law.masters
    arms = tuple(arm_model(name) for name in robots.models)
    baseline = law.variant == "baseline"
    alpha = np.where(np.arange(n) < m, law.alpha_master, law.alpha_slave)
    beta0 = np.tile(law.beta_constant, (n, 1)) if baseline else np.zeros((n, 3))  # beta(0) = 0, §4
    controllers = tuple(
        {
            "alpha": float(alpha[i]),
            "K": law.K,
            "gamma_k": law.gamma_k,
            "gamma_d": law.gamma_d,
            "gamma_mu": law.gamma_mu,
            "theta_k": np.array(law.theta_k0[name], dtype=float),
            "theta_d": arm.theta_d.copy() if law.theta_d0 == "true" else None,
            "redundancy_gain": law.redundancy_gain if arm.n > 2 else 0.0,
            "redundancy_target": nearest_target(law.redundancy_target, robots.initial_q[i][1])
            if law.redundancy_wrap and arm.n > 2
            else law.redundancy_target,
            "k_mu": law.k_mu if baseline else 0.0,
            "boundary_layer": law.boundary_layer,
            "regressor_rates": law.regressor_rates,
            "jdot_adaptation": law.jdot_adaptation,
            "theta_k_bounds": law.theta_k_bounds,
        }
        for i, (name, arm) in enumerate(zip(robots.models, arms, strict=True))
    )
    return TaskspaceParams(
        arms=arms,
        masters=m,
        adjacency=law.adjacency(n),
        pinning=np.array(law.pinning, dtype=float),
        offsets=np.array(law.offsets, dtype=float),
        leader=law.leader(),
        alpha=alpha,
        gamma_beta=None if baseline else np.full(3, law.gamma_beta),
        beta0=beta0,
        controllers=controllers,
        scheme=law.estimator_scheme,
        estimator_step=law.estimator_step,
        measured_masters=law.slave_reference == "measured",
        failure=None if law.failure is None else (law.failure.master - 1, law.failure.time),
        continuous=law.controller == "continuous",
        timing=Timing(
            fixed=None
            if law.controller == "continuous" or law.period == "adaptive"
            else law.period,
            step_max=law.step_max,
            floor=law.step_floor,
            safety=law.step_safety,
        ),
        rtol=law.rtol,
        atol=law.atol,
        rhs_limit=law.rhs_limit,
    )


def build(law: TaskspaceConfig, robots: Robots, period: float, rng: np.random.Generator):
    """The estimators and the arm controllers of one run, sampled at ``period`` [s] when digital."""
    return TaskspaceLaw(params(law, robots), period)


def choose_loop(law: TaskspaceConfig, plant: str):
    """The continuous law on the ideal plant is the LSODA oracle; everything else runs as each
    arm's digital controller stepping the plant (on MuJoCo, MuJoCo's own loop)."""
    from formation_mj.papers.taskspace import loop  # SciPy and Pinocchio: imported when it runs

    return loop.continuous if law.controller == "continuous" and plant == "ideal" else loop.digital


KIND = PaperKind(
    name="taskspace",
    config=TaskspaceConfig,
    build=build,
    loop=choose_loop,
    signals=metrics.signals,
    metrics=(metrics.convergence,),
    constants=("estimator_step_s",),
    points="x",
    figures="formation_mj.papers.taskspace.figures",
    rerun="formation_mj.papers.taskspace.rerun",
    report_tables=report.finding,
    sweep_report=report.sweep,
    report_rows=(
        ("estimators on their sliding surfaces from t_1 [s]", ("estimator_settling_s",)),
        (
            "max ||x-tilde||, ||x-tilde dot|| at the claims' settling times [m, m/s]",
            ("position_agreement_at_claim_m", "velocity_agreement_at_claim_m_s"),
        ),
        (
            "max formation error at its claim's settling time, at the end [m]",
            ("formation_error_at_claim_m", "formation_error_final_m"),
        ),
        (
            "settling below the bounds: positions, velocities, formation [s]",
            (
                "position_agreement_settling_s",
                "velocity_agreement_settling_s",
                "formation_settling_s",
            ),
        ),
        (
            "largest rise of V_1 above its running minimum / V_1(t_1), Theorem 2",
            ("lyapunov_rise_max",),
        ),
        ("largest joint torque [N m]", ("max_torque_Nm",)),
        ("largest adaptive gain beta", ("max_beta",)),
        ("largest link-length estimate error at the end [m]", ("link_length_error_final_m",)),
        (
            "estimator step [s]; implicit steps off the surface",
            ("estimator_step_s", "clipped_estimator_steps"),
        ),
        (
            "closed-loop right-hand sides (continuous) or controller periods (digital) per "
            "simulated s",
            ("rhs_evaluations_per_s",),
        ),
        (
            "digital controller: periods (all robots), shortest period [s], periods at the floor",
            ("controller_periods", "shortest_period_s", "floored_periods"),
        ),
        ("smallest link-length estimate theta-hat_k over the run [m]", ("smallest_theta_k_m",)),
    ),
    hypotheses=hypotheses.check,
)
