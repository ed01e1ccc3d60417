"""Every claim's bound is fixed before its run (from the scenario and the robot model), and every
claim of every scenario can fail: a signal past its bound fails it, one inside passes it."""

import pytest

from formation_mj import spec
from formation_mj.check import claims_can_fail_and_pass
from formation_mj.evaluate import judge
from formation_mj.runner import run

NAMES = spec.builtin_names()


def _allowances(s, plant: str) -> dict[str, float]:
    """The metrics the claims' allowances name, from a short run on the plant (only seed 001's
    no-collision has one); {} for a scenario without allowances."""
    if not any(c.allowance for c in s.claims):
        return {}
    outcome = judge(run(s, plant, duration=0.05))
    return {c.allowance: outcome.metrics[c.allowance] for c in s.claims if c.allowance}


@pytest.mark.parametrize("name", NAMES)
def test_every_claim_can_fail_and_can_pass(name):
    """Constant signals just past and just inside each claim's bound (less its allowance, on
    each plant), over a run that covers its window: the first fails, the second passes."""
    s = spec.load(name)
    for plant in s.plants if any(c.allowance for c in s.claims) else s.plants[:1]:
        assert claims_can_fail_and_pass(s, _allowances(s, plant)) == []


def test_the_no_collision_bound_does_not_depend_on_the_run_it_judges():
    """Seed 001's allowance is the same for the shipped law and for one without its repulsive
    field (epsilon = 0), whose pairs close faster and nearer (the old allowance grew with the
    closing speed the run showed, so such a run loosened its own bound): without the field,
    the allowance claim fails on the ideal plant, and on MuJoCo the bodies touch."""
    shipped = spec.load("tvf-quadrifolium")
    unfielded = spec.load("tvf-quadrifolium", ["law.epsilon_factor=0"])
    allowed = "no-collision-less-sampling-allowance"
    for plant, fails in (("ideal", allowed), ("mujoco", "bodies-apart")):
        a, b = (judge(run(s, plant, duration=3.0)) for s in (shipped, unfielded))
        assert a.metrics["entry_allowance_m"] == b.metrics["entry_allowance_m"] > 0
        assert b.metrics["min_pair_distance"] < a.metrics["min_pair_distance"]  # nearer passes
        if plant == "ideal":  # and faster entries into the field, which loosened the old bound
            assert b.metrics["entry_closing_speed_m_s"] != a.metrics["entry_closing_speed_m_s"]
        claims = {c.id: c for c in b.claims}
        assert claims[fails].passed is False, plant
        assert claims[allowed].bound == pytest.approx(
            0.3 - a.metrics["entry_allowance_m"], abs=1e-15
        )
