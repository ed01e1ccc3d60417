"""Claims: a paper's promises as executable checks, each with its measured value and bound."""

import numpy as np

from formation_mj.recording import ClaimResult
from formation_mj.schema import Claim


def evaluate(
    claim: Claim, t: np.ndarray, series: dict[str, np.ndarray], metrics: dict[str, float]
) -> ClaimResult:
    """Check one claim against the recorded signals (and the metric its allowance names).

    Raises:
        KeyError: the claim names a signal or metric the run does not produce.
    """
    x = np.atleast_1d(series[claim.signal] if claim.signal in series else metrics[claim.signal])
    bound = claim.bound - (metrics[claim.allowance] if claim.allowance else 0.0)
    if claim.check in ("below_after", "above_after"):
        window = x[t >= claim.after] if x.shape == t.shape else x
        if window.size == 0:
            nan = float("nan")
            return ClaimResult(
                claim.id, None, nan, bound, nan, claim.source, claim.check, claim.after
            )
        if claim.check == "below_after":
            measured = float(window.max())
            margin = bound - measured
        else:
            measured = float(window.min())
            margin = measured - bound
        passed = margin >= 0
    elif claim.check in ("min_at_least", "min_above"):
        measured = float(x.min())
        margin = measured - bound
        passed = margin >= 0 if claim.check == "min_at_least" else margin > 0
    else:  # max_at_most, max_below
        measured = float(x.max())
        margin = bound - measured
        passed = margin >= 0 if claim.check == "max_at_most" else margin > 0
    if np.isnan(measured):  # a signal undefined where judged (a run too short to reach it): n/a
        return ClaimResult(
            claim.id, None, measured, bound, measured, claim.source, claim.check, claim.after
        )
    return ClaimResult(
        claim.id, bool(passed), measured, bound, margin, claim.source, claim.check, claim.after
    )


def evaluate_all(
    claims: tuple[Claim, ...],
    t: np.ndarray,
    series: dict[str, np.ndarray],
    metrics: dict[str, float],
) -> list[ClaimResult]:
    """Every claim of a scenario, in file order."""
    return [evaluate(c, t, series, metrics) for c in claims]
