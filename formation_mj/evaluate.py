"""From a finished run to its judged outcome: signals -> metrics -> claims -> published rows."""

from dataclasses import dataclass

import numpy as np

from formation_mj import __version__
from formation_mj.claims import ClaimResult, evaluate_all
from formation_mj.errors import ScenarioError
from formation_mj.metrics import METRICS, SIGNALS, metrics, signals
from formation_mj.runner import RunResult
from formation_mj.spec import ScenarioSpec, to_dict


@dataclass
class Outcome:
    """A run with its metrics and claims."""

    result: RunResult
    series: dict[str, np.ndarray]
    metrics: dict[str, float]
    claims: list[ClaimResult]

    @property
    def passed(self) -> bool:
        """Whether no claim fails (claims a shortened run could not check do not count)."""
        return all(c.passed is not False for c in self.claims)

    def summary(self) -> dict:
        """The ``summary.json`` contract (see README)."""
        r = self.result
        return json_safe(
            {
                "scenario": r.spec.name,
                "version": __version__,
                "paper": r.spec.paper.model_dump(),
                "plant": r.plant,
                "seed": r.seed,
                "sim_time_s": r.sim_time_s,
                "wall_time_s": r.wall_time_s,
                "physics_steps": r.physics_steps,
                "control_period_s": r.period,
                "timestep_s": r.timestep,
                "real_time_factor": r.sim_time_s / r.wall_time_s if r.wall_time_s > 0 else None,
                "metrics": self.metrics,
                "claims": [c.as_dict() for c in self.claims],
                "published": [
                    {
                        "quantity": p.quantity,
                        "paper": p.paper,
                        "measured": self.metrics[p.metric],
                        "metric": p.metric,
                    }
                    for p in r.spec.published
                ],
                "spec": to_dict(r.spec),
            }
        )


def json_safe(x):
    """NaN and infinities become null: JSON has no such numbers."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def check_names(spec: ScenarioSpec) -> None:
    """Every signal, allowance and metric a scenario's claims and published rows name exists.

    Raises:
        ScenarioError: naming the first unknown one, before any run.
    """
    signals_, metrics_ = SIGNALS[spec.law.kind], METRICS[spec.law.kind]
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


def judge(result: RunResult) -> Outcome:
    """Metrics and claims of a run."""
    series = signals(result)
    values = metrics(result, series)
    claims = evaluate_all(result.spec.claims, result.recording.t, series, values)
    return Outcome(result, series, values, claims)
