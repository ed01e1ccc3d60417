"""Seed 002 as a PaperKind: the reconstructed law built from the ``[law]`` table (over a run axis),
and the linearised prediction as its constants."""

import numpy as np

from formation_mj.kinds import PaperKind
from formation_mj.papers.observer import hypotheses, metrics
from formation_mj.papers.observer.characterisation import report
from formation_mj.papers.observer.config import ObserverConfig
from formation_mj.papers.observer.law import Gains, ObserverLaw
from formation_mj.papers.observer.reference import turn_rate
from formation_mj.papers.observer.report import objectives
from formation_mj.papers.observer.spectrum import predict
from formation_mj.schema import Robots


def gains(law: ObserverConfig, n: int) -> Gains:
    """One run's parameters as a batch of one."""
    a, b = law.graph(n)
    one = np.ones((1, 1))
    return Gains(
        a=a[None],
        b=b[None],
        offsets=np.array(law.offsets, dtype=float).T[None],
        k_omega=law.k_omega * one,
        k_zeta=law.k_zeta * one,
        mu=law.mu * one,
        k1=law.k1 * one,
        k2=law.k2 * one,
        leaders=(law.leader,),
        leader_of=np.zeros(1, dtype=int),
    )


def build(law: ObserverConfig, robots: Robots, period: float, rng: np.random.Generator):
    """The law at the control period; its constants are the linearised prediction."""
    controller = ObserverLaw(gains(law, robots.n), period)
    a, b = law.graph(robots.n)
    controller.constants = predict(
        a, b, law.k_omega, law.k_zeta, law.mu, law.k1, law.k2, turn_rate(law.leader), period
    )
    return controller


KIND = PaperKind(
    name="observer",
    config=ObserverConfig,
    build=build,
    signals=metrics.signals,
    metrics=(metrics.characterisation,),
    constants=(
        "lambda_min_re",
        "observer_lambda_min_re",
        "rate_observer",
        "rate_heading",
        "rate_z23",
        "rate_predicted",
        "hurwitz",
        "observer_sampled_stable",
    ),
    points="positions",
    figures="formation_mj.papers.observer.figures",
    rerun="formation_mj.papers.observer.rerun",
    report_rows=(
        ("min Re eig(L + B), of L + mu B", ("lambda_min_re", "observer_lambda_min_re")),
        ("predicted rate, measured rate [1/s]", ("rate_predicted", "rate_measured")),
        ("settling time, all objectives [s]", ("settling_s",)),
        (
            "tracking error left, lateral part [m]",
            ("tracking_error_final_m", "lateral_error_final_m"),
        ),
    ),
    report_tables=objectives,
    batched=True,
    sweep_report=report,
    hypotheses=hypotheses.check,
)
