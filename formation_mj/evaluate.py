"""From a finished run to its judged outcome: signals -> metrics -> claims -> published rows."""

import numpy as np

from formation_mj import __version__, tasks
from formation_mj.claims import evaluate_all
from formation_mj.errors import ScenarioError
from formation_mj.metrics import common
from formation_mj.recording import Outcome, RunResult
from formation_mj.registry import PAPERS
from formation_mj.schema import ScenarioSpec
from formation_mj.spec import to_dict


def json_safe(x):
    """NaN and infinities become null: JSON has no such numbers; arrays become lists."""
    if isinstance(x, np.ndarray | np.generic):
        return json_safe(x.tolist())
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def names(spec: ScenarioSpec) -> tuple[frozenset[str], frozenset[str]]:
    """The claim series and the metrics a run of this scenario has."""
    paper = PAPERS[spec.law.kind]
    signals_, metrics_ = paper.signal_names, paper.metric_names | common.produces
    if spec.task is not None:  # a task's own series and costs, whatever the law
        signals_, metrics_ = signals_ | tasks.signals.produces, metrics_ | tasks.metrics.produces
    return signals_, metrics_


def check_names(spec: ScenarioSpec) -> None:
    """Every signal, allowance and metric a scenario's claims and published rows name exists.

    Raises:
        ScenarioError: naming the first unknown one, before any run.
    """
    signals_, metrics_ = names(spec)
    for k, c in enumerate(spec.claims):
        if c.signal not in signals_ | metrics_:
            raise ScenarioError(
                spec.source,
                f"claims.{k}.signal",
                f"unknown signal {c.signal!r} (known: {', '.join(sorted(signals_ | metrics_))})",
            )
        if c.allowance and c.allowance not in metrics_:
            raise ScenarioError(
                spec.source, f"claims.{k}.allowance", f"unknown metric {c.allowance!r}"
            )
    for k, p in enumerate(spec.published):
        if p.metric not in metrics_:
            raise ScenarioError(
                spec.source, f"published.{k}.metric", f"unknown metric {p.metric!r}"
            )


def metrics(result: RunResult, series: dict[str, np.ndarray]) -> dict[str, float]:
    """Scalar metrics of a run: the paper's own, the costs every run has, the law's constants."""
    out: dict[str, float] = {}
    for produce in PAPERS[result.spec.law.kind].metrics:
        out.update(produce(result, series))
    out.update(common(result))
    if result.spec.task is not None:
        out.update(tasks.metrics(result, series))
    out.update({k: float(v) for k, v in result.constants.items()})
    return out


def judge(result: RunResult) -> Outcome:
    """Claim series, metrics and claims of a run (a task's series and costs beside the law's)."""
    series = PAPERS[result.spec.law.kind].signals(result)
    if result.spec.task is not None:
        series = {**series, **tasks.signals(result)}
    values = metrics(result, series)
    claims = evaluate_all(result.spec.claims, result.recording.t, series, values)
    return Outcome(result, series, values, claims)


def summary(outcome: Outcome) -> dict:
    """The ``summary.json`` contract (see README)."""
    r = outcome.result
    return json_safe(
        {
            "scenario": r.spec.name,
            "version": __version__,
            "paper": r.spec.paper.model_dump(),
            "plant": r.plant,
            "seed": r.seed,
            "seed_draws": list(r.seed_draws),
            "sim_time_s": r.sim_time_s,
            "wall_time_s": r.wall_time_s,
            "phase_s": r.phase_s,
            "raw_steps_per_s": r.raw_steps_per_s,
            "physics_steps": r.physics_steps,
            "control_period_s": r.period,
            "timestep_s": r.timestep,
            "real_time_factor": r.sim_time_s / r.wall_time_s if r.wall_time_s > 0 else None,
            "metrics": outcome.metrics,
            "counts": r.counts,
            "claims": [c.as_dict() for c in outcome.claims],
            "published": [
                {
                    "quantity": p.quantity,
                    "paper": p.paper,
                    "measured": outcome.metrics[p.metric],
                    "metric": p.metric,
                }
                for p in r.spec.published
            ],
            "spec": to_dict(r.spec),
        }
    )
