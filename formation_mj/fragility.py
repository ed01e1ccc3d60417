"""Fragile verdicts: a verdict that a relative 1e-9 move of the starts and gains reverses says
more of rounding than of the law.

An ensemble of K members about the shipped point of a scenario's domain (each element moved by a
relative draw in [-1e-9, 1e-9] from the run's seed, ``Space.perturbed``) runs as the jobs of a
sweep (one batch where its paper batches). A nominal verdict is ``robust`` when every member
agrees with it, else ``fragile k/K`` (k members disagree), with the members' margin range. A
member that diverged disagrees with a pass. The exit status stays the nominal verdicts'.
"""

import dataclasses

import numpy as np

from formation_mj.domain import FRAGILITY, Space
from formation_mj.falsify import margin_of
from formation_mj.recording import ClaimResult, Outcome
from formation_mj.sweep import Job, execute

# The ensemble's own stream of a run's seed (apart from the run's named streams).
STREAM = 0x46524147


def ensemble(space: Space, plant: str, k: int, duration: float | None = None, workers: int = 1,
             backend=None) -> list[dict]:  # fmt: skip
    """The rows (``sweep`` rows) of ``k`` members about the shipped point of ``space``."""
    rng = np.random.default_rng(np.random.SeedSequence(space.seed, spawn_key=(STREAM,)))
    points = space.perturbed(rng, k, FRAGILITY)
    jobs = [
        Job(i, space.spec.source, space.overrides(p), plant, space.seed, duration)
        for i, p in enumerate(points)
    ]
    return execute(jobs, workers, backend=backend)


def mark(claim: ClaimResult, rows: list[dict]) -> dict | None:
    """The robustness of one nominal verdict over the members' rows; None for an n/a claim."""
    if claim.passed is None:
        return None
    verdicts, margins = [], []
    for row in rows:
        m = margin_of(row, claim.id)
        margins.append(m)
        if row.get("error"):
            verdicts.append(False)
        else:
            verdicts.append(next(c["passed"] for c in row["claims"] if c["id"] == claim.id))
    disagree = sum(v is not None and v != claim.passed for v in verdicts)
    finite = [m for m in margins if np.isfinite(m)]
    return {
        "mark": "robust" if disagree == 0 else f"fragile {disagree}/{len(rows)}",
        "members": len(rows),
        "disagree": disagree,
        "margin_min": min(margins, default=None),
        "margin_max": max(finite, default=None),
    }


def judged(outcome: Outcome, rows: list[dict]) -> Outcome:
    """The outcome with each claim's robustness over the members' rows."""
    claims = [dataclasses.replace(c, robustness=mark(c, rows)) for c in outcome.claims]
    return dataclasses.replace(outcome, claims=claims)


def label(claim: ClaimResult) -> str:
    """A claim's robustness as tables show it: ``robust (K)``, ``fragile k/K [lo, hi]``, or ""."""
    r = claim.robustness
    if r is None:
        return ""
    if r["disagree"] == 0:
        return f"robust ({r['members']})"
    lo, hi = r["margin_min"], r["margin_max"]
    span = "" if lo is None or hi is None else f" [{lo:+.3g}, {hi:+.3g}]"
    return f"{r['mark']}{span}"
