"""Seed 000: the circle law's parts, the communication layer, and the sampled loop's exact identities."""

import math

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.errors import ScenarioError
from formation_mj.network import Events, Network, inter_event_times, max_events_per_sample
from formation_mj.papers.circle.law import (
    ccw_angles,
    label_anonymous,
    left_null_vector,
    spacing_laplacian,
)
from formation_mj.runner import run

NONUNIFORM = np.array(
    [np.pi / 4, np.pi / 3, 3 * np.pi / 8, 7 * np.pi / 24, np.pi / 3, 5 * np.pi / 12]
)


def test_ccw_angles_sum_to_two_pi_exactly_when_in_order():
    angles = np.array([0.1, 1.0, 2.0, 3.5, 5.0, 6.0])
    p_hat = np.stack([np.cos(angles), np.sin(angles)], 1) * np.arange(1, 7)[:, None]
    alpha = ccw_angles(p_hat)
    assert alpha.sum() == pytest.approx(2 * np.pi, abs=1e-12)
    np.testing.assert_allclose(alpha[:-1], np.diff(angles))
    swapped = p_hat[[0, 2, 1, 3, 4, 5]]  # R2 and R3 exchanged: the order is broken
    assert ccw_angles(swapped).sum() == pytest.approx(4 * np.pi, abs=1e-12)


def test_labels_follow_the_three_rules():
    rng = np.random.default_rng(0)
    target = np.array([1.0, 1.0])
    pts = target + np.array([[0.0, 2.0], [2.0, 0.0], [1.0, 0.0], [-1.0, -1.0], [0.0, 2.0]])
    order = label_anonymous(pts, target, rng)
    # angle 0 (two on one ray: nearer first), then pi/2 (two at one point: either), then 5 pi/4
    assert list(order[:2]) == [2, 1]
    assert set(order[2:4]) == {0, 4}
    assert order[4] == 3


def test_spacing_laplacian_is_the_papers_ld_transposed():
    lt = spacing_laplacian(NONUNIFORM)
    np.testing.assert_allclose(lt.sum(axis=1), 0, atol=1e-15)  # a Laplacian: rows sum to 0
    a = NONUNIFORM
    # the paper's printed L_d, first row: [a2/(a2+a1) + aN/(aN+a1), -a1/(a2+a1), 0, .., -a1/(aN+a1)]
    ld_row1 = np.zeros(6)
    ld_row1[[0, 1, 5]] = [
        a[1] / (a[1] + a[0]) + a[5] / (a[5] + a[0]),
        -a[0] / (a[1] + a[0]),
        -a[0] / (a[5] + a[0]),
    ]
    np.testing.assert_allclose(lt.T[0], ld_row1)
    xi = left_null_vector(lt)
    np.testing.assert_allclose(xi @ lt, 0, atol=1e-14)
    assert xi.sum() == pytest.approx(1) and (xi > 0).all()
    np.testing.assert_allclose(left_null_vector(spacing_laplacian(np.full(6, np.pi / 3))), 1 / 6)


def test_network_counts_loses_and_delays():
    listens = np.array([[0, 1, 1], [1, 0, 0], [1, 1, 0]], dtype=bool)
    net = Network(listens, np.random.default_rng(0), delay=2)
    net.broadcast(0, np.array([[True, True, False]]), np.array([[10.0, 20.0, 30.0]]))
    assert np.isnan(net.receive(1)).all()  # not yet: two samples of delay
    (inbox,) = net.receive(2)
    assert inbox[0, 1] == 20.0 and inbox[1, 0] == 10.0 and inbox[2, 0] == 10.0
    assert inbox[2, 1] == 20.0 and np.isnan(inbox[0, 2])
    np.testing.assert_array_equal(net.transmissions, [[1, 1, 0]])
    np.testing.assert_array_equal(net.delivered, [[1, 1, 2]])
    deaf = Network(listens, np.random.default_rng(0), loss=1.0)
    deaf.broadcast(0, np.ones((1, 3), dtype=bool), np.ones((1, 3)))
    assert np.isnan(deaf.receive(5)).all() and deaf.lost.sum() == listens.sum()


def test_stacked_networks_keep_each_runs_delay_loss_and_draws():
    """Runs of one batch: each its own delay, loss and generator, as on its own."""
    listens = np.array([[0, 1], [1, 0]], dtype=bool)

    def net(delay, loss, seed):
        return Network(listens, np.random.default_rng(seed), loss=loss, delay=delay)

    alone = [net(0, 0.0, 1), net(2, 0.0, 2), net(1, 0.5, 3)]
    both = Network.stack([net(0, 0.0, 1), net(2, 0.0, 2), net(1, 0.5, 3)])
    for k in range(6):
        values = np.arange(6.0).reshape(3, 2) + 10 * k
        senders = np.array([[True, k % 2 == 0], [True, True], [k < 4, True]])
        for r, one in enumerate(alone):
            one.broadcast(k, senders[r : r + 1], values[r : r + 1])
        both.broadcast(k, senders, values)
        inbox = both.receive(k)
        for r, one in enumerate(alone):
            np.testing.assert_array_equal(inbox[r], one.receive(k)[0])
    for r, one in enumerate(alone):
        assert one.lost.tolist() == both.lost[r : r + 1].tolist()
        assert one.delivered.tolist() == both.delivered[r : r + 1].tolist()


def test_events_zeno_check_sees_two_events_in_one_sample():
    events = Events(1, 2)
    events.record(3, np.array([[True, False]]))
    events.record(7, np.array([[True, True]]))
    samples = events.of_run(0)
    assert max_events_per_sample(samples) == 1
    np.testing.assert_allclose(inter_event_times(samples, 0.01)[0], [0.04])
    events.record(7, np.array([[False, True]]))
    assert max_events_per_sample(events.of_run(0)) == 2


def test_self_trigger_waits_for_the_first_sample_after_the_interval():
    """(45) on the sampled loop: after an event at sample k, whose recorded bound is the interval
    tau it predicted, a robot's next event is at k + max(1, ceil(tau / h)) exactly, on the
    compiled loop (ideal) and the per-sample one (MuJoCo)."""
    s = spec.load("circle-st-uniform")
    h = s.run.period("ideal")
    for plant in ("ideal", "mujoco"):
        cols = run(s, plant, duration=3.0).recording.columns
        for i in range(cols["event"].shape[1]):
            (ks,) = np.nonzero(cols["event"][:, i])
            assert len(ks) > 3, plant
            tau = cols["zeno_bound"][ks[:-1], i]
            expected = ks[:-1] + np.maximum(1, np.ceil(tau / h - 1e-9)).astype(int)
            np.testing.assert_array_equal(ks[1:], expected, err_msg=f"{plant} R{i + 1}")


def test_periodic_sampled_loop_turns_each_robot_by_the_exact_zoh_angle():
    """Under (12) with a zero-order hold, p_{k+1} = (I + h M) p_k, M = phi g [[k l, -1], [1, k l]]:
    robot i turns about the target by atan2(h phi g_i, 1 + h phi g_i k_r l_i) per sample, exactly."""
    s = spec.load("circle-periodic-uniform")
    r = run(s, "ideal", duration=0.5)
    cols, law = r.recording.columns, s.law
    p_hat = cols["positions"] - np.array(law.target)
    theta = np.unwrap(np.arctan2(p_hat[..., 1], p_hat[..., 0]), axis=0)
    alpha = cols["alpha"]
    a, a_minus = np.array(law.desired_angles), np.roll(law.desired_angles, 1)
    g = 1 + (a_minus / (a + a_minus) * alpha - a / (a + a_minus) * np.roll(alpha, 1, axis=1)) / (
        2 * np.pi
    )  # eq. (13)
    kl = law.k_r * (law.radius**2 - (p_hat**2).sum(-1))
    h = r.period
    expected = np.arctan2(h * law.phi * g, 1 + h * law.phi * g * kl)[:-1]
    np.testing.assert_allclose(np.diff(theta, axis=0), expected, atol=1e-12)


def test_counts_follow_the_schedules():
    periodic = run(spec.load("circle-periodic-uniform"), "ideal", duration=2.0)
    event = run(spec.load("circle-et-uniform"), "ideal", duration=2.0)
    selft = run(spec.load("circle-st-uniform"), "ideal", duration=2.0)
    samples = len(periodic.recording.t)
    np.testing.assert_array_equal(periodic.counts["computations"], samples)
    np.testing.assert_array_equal(periodic.counts["transmissions"], samples)
    np.testing.assert_array_equal(event.counts["transmissions"], samples)  # monitored every sample
    assert (event.counts["computations"] <= samples).all()
    np.testing.assert_array_equal(selft.counts["transmissions"], selft.counts["computations"])
    for r in (periodic, event, selft):  # the recorded event flags are the layer's log
        np.testing.assert_array_equal(
            r.recording.columns["event"].sum(axis=0), r.counts["computations"]
        )


def _bound(law, l_now: np.ndarray) -> np.ndarray:
    """The bound the law states at sample 0 for robots at |l_i| = l_now (1, N), every robot due:
    (33) event-triggered, (45) self-triggered (``kernel.decide``, the law's one copy)."""
    from formation_mj.papers.circle import kernel

    runs, n = l_now.shape
    _, _, numbers = law._numbers
    alpha = np.array(law.rows["alpha_star"], dtype=float)
    ones, zeros = np.ones((runs, n)), np.zeros((runs, n))
    state = (np.zeros((runs, n), bool), np.zeros((runs, n), np.int64), zeros.copy(), zeros.copy(),
             zeros.copy(), np.full((runs, n), law.h), np.zeros(runs, np.int64))  # fmt: skip
    zeno = np.empty((runs, n))
    kernel.decide(0, law.h, law.schedule, np.zeros((runs, n, 2)), alpha, np.asarray(l_now, float),
                  ones, ones, ones, law._prev, *numbers, *state, np.empty((runs, n, 2)),
                  np.empty((runs, n), bool), zeno, np.zeros(runs, np.int64))  # fmt: skip
    return zeno


def test_log_space_thresholds_equal_the_formulas_where_they_do_not_overflow():
    from formation_mj.papers.circle.kind import build

    s = spec.load("circle-st-nonuniform", ["law.trigger_length_unit=1.0"])
    law = build(s.law, s.robots, 0.01, np.random.default_rng(0))
    l_now = np.array([[0.5, -1.0, 2.0, 0.0, -3.0, 1.5]])
    tau = _bound(law, l_now)
    p, norm_lt = law.p, law.constants["norm_Ld"]
    direct = 2 * math.pi / (p.phi * (p.b + 1) * norm_lt * p.rho * np.exp(np.abs(l_now)))
    np.testing.assert_allclose(tau, direct, rtol=1e-12)  # (45)
    overflow = _bound(law, np.full((1, 6), 1e4))
    assert (overflow == 0.0).all()  # e^{1e4} overflows: zero, not NaN


@pytest.mark.parametrize(
    ("override", "key", "words"),
    [
        ("law.a=0.2", "law.a", "condition (35)"),
        ("law.desired_angles=[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "law.desired_angles", "not 2 pi"),
        ("law.desired_angles=[3.14159265358979, 3.14159265358979]", "law.desired_angles", "N = 6"),
        ("law.sigma=1.0", "law.sigma", "less than 1"),
        ("law.rho=1.0", "law.rho", "greater than 1"),
        ("robots.random.radius_min=200.0", "robots.random.radius_min", "below radius_max"),
    ],
)
def test_impossible_circle_parameters(override, key, words):
    with pytest.raises(ScenarioError) as err:
        spec.load("circle-et-uniform", [override])
    assert err.value.key == key and words in err.value.message


def test_the_zeno_margin_is_the_measured_interval_plus_h_less_the_bound_at_its_event():
    from formation_mj.papers.circle.metrics import zeno_margin

    times = [np.array([0.01, 0.02]), np.array([0.02])]  # events at 0, 0.01, 0.03 and 0, 0.02
    bounds = [np.array([0.005, 0.05, 0.001]), np.array([0.0, 0.3])]  # 0: underflowed, skipped
    out = zeno_margin(times, bounds, 0.01)
    # intervals 0.01 (bound 0.005) and 0.02 (bound 0.05): 0.015 and -0.02
    assert out["zeno_margin_s"] == pytest.approx(-0.02, abs=1e-15)
    assert out["zeno_informative_events"] == 1  # only 0.05 exceeds h
    assert math.isnan(zeno_margin([np.array([])], [np.array([0.1])], 0.01)["zeno_margin_s"])


def test_the_events_bound_is_the_one_the_law_states_at_each_event():
    """Each event records the bound (33)/(45) on the interval it opens; under self-triggering the
    scheduled interval is (45) rounded up to the sampling, so no-zeno holds by construction."""
    for name in ("circle-et-uniform", "circle-st-uniform"):
        r = run(spec.load(name), "ideal", duration=2.0)
        c = r.counts
        assert [len(b) for b in c["event_bounds"]] == list(c["computations"])
        assert [len(t) + 1 for t in c["inter_event_times"]] == list(c["computations"])
    from formation_mj.papers.circle.metrics import zeno_margin

    m = zeno_margin(c["inter_event_times"], c["event_bounds"], r.period)  # self-triggered
    assert m["zeno_margin_s"] >= r.period - 1e-12


@pytest.mark.parametrize("name", ["circle-et-uniform", "circle-st-uniform"])
def test_the_reports_exponent_limit_and_sigma_bring_the_bound_to_h(name):
    """At |l_i| = the report's limit the law's own bound is h; at the run's largest |l_i| after
    settling, the report's sigma makes (33) h."""
    from formation_mj.evaluate import judge
    from formation_mj.papers.circle.kind import build
    from formation_mj.papers.circle.report import _exponent_limit, _sigma_needed, zeno

    s = spec.load(name, ["law.trigger_length_unit=1.0"])
    o = judge(run(s, "ideal", duration=25.0))
    h, limit = o.result.period, _exponent_limit(o)
    law = build(s.law, s.robots, h, np.random.default_rng(0))
    if s.law.trigger == "self":
        np.testing.assert_allclose(_bound(law, np.full((1, 6), limit)), h, rtol=1e-9)
        assert math.isnan(_sigma_needed(o))
    else:
        np.testing.assert_allclose(_bound(law, np.full((1, 6), limit)), h, rtol=1e-9)
        sigma = _sigma_needed(o)
        lifted = spec.load(name, ["law.trigger_length_unit=1.0", f"law.sigma={min(sigma, 0.99)}"])
        if sigma < 0.99:  # an admissible sigma: check it lifts the bound to h
            law = build(lifted.law, lifted.robots, h, np.random.default_rng(0))
            big = np.full((1, 6), o.metrics["l_scaled_max_after_settling"])
            np.testing.assert_allclose(_bound(law, big), h, rtol=1e-9)
    lines = zeno([[o]])
    assert lines[0].startswith("## Zeno") and s.name in "\n".join(lines)


# A state circle-et-uniform-zeno passes through (t = 16.1213 s, R3 has just triggered): the
# spacing ratios delta_i, the values delta_hat_i held since each robot's last event, and l_i.
ZENO_DELTA = [1.171686833868108, 1.1409713440572407, 0.8629342713993434,
              0.5848567501990238, 0.831763272934246, 1.407787527542025]  # fmt: skip
ZENO_DELTA_HAT = [1.171224282859977, 1.1419079174212228, 0.8629342713993434,
                  0.5835518259225481, 0.830669405753849, 1.41008815483501]  # fmt: skip
ZENO_L = [-0.274793664137178, 2.6450046696409117, 0.5351887135366269,
          0.6393900728580775, 2.08745399489635, -1.4967067189791123]  # fmt: skip


def _paper_model_events(delta, delta_hat, l_frozen, horizon, phi=0.4, sigma=0.5, rho=1.5):
    """Seed 000's own model, exact: the spacing dynamics (22), delta' = -(phi / 2 pi) L_d^T
    delta_hat, constant between events (delta, e and delta_bar affine in time), each robot's
    next event the earliest root of |e_i(t)| = c_i |delta_bar_i(t)| of trigger (23), l_i frozen
    as in (31)-(33). None of the project's law code but L_d^T and gamma. -> per robot, its
    event times [s]."""
    n = len(delta)
    lt = spacing_laplacian(np.full(n, 2 * np.pi / n))
    gamma = np.sqrt(left_null_vector(lt))
    c = sigma * gamma / (np.linalg.norm(gamma[:, None] * lt, 2) * rho * np.exp(np.abs(l_frozen)))
    delta, delta_hat = np.array(delta), np.array(delta_hat)
    t, events = 0.0, [[] for _ in range(n)]
    while True:
        v = -phi / (2 * np.pi) * lt @ delta_hat
        a, b = delta_hat - delta, -v  # e_i(s) = a + b s
        d0, d1 = lt @ delta, lt @ v  # delta_bar_i(s) = d0 + d1 s
        first = np.full(n, np.inf)
        for i in range(n):
            for sign in (1.0, -1.0):  # e_i = +- c_i delta_bar_i, a root where |e_i| overtakes
                den, num = b[i] - sign * c[i] * d1[i], sign * c[i] * d0[i] - a[i]
                s = num / den if den else -1.0
                after = s * (1 + 1e-9) + 1e-300
                if 0 < s < first[i] and abs(a[i] + b[i] * after) > c[i] * abs(
                    d0[i] + d1[i] * after
                ):
                    first[i] = s
        j = int(np.argmin(first))
        if t + first[j] > horizon or first[j] < 1e-15:  # past the horizon, or at double's grain
            return [np.array(e) for e in events]
        t += first[j]
        delta = delta + v * first[j]
        delta_hat[j] = delta[j]  # robot j's event: e_j = 0
        events[j].append(t)


def test_the_papers_own_model_is_zeno_for_a_robot_other_than_m():
    """Theorem 1 bounds the next interval of robot m = argmax_j |gamma_j delta_bar_j| by (33);
    for another robot, whose delta_bar_i is crossing zero, trigger (23) fires ever faster: its
    intervals shrink by a constant ratio, infinitely many events before a finite time, each far
    below the bound (33) the scenario's no-zeno claim holds it to (the failure it reports)."""
    lt = spacing_laplacian(np.full(6, np.pi / 3))
    gamma = np.sqrt(left_null_vector(lt))
    m = int(np.argmax(np.abs(gamma * (lt @ np.array(ZENO_DELTA)))))
    assert m == 5  # R6 is m; R3 (index 2) is not
    r3 = np.diff(np.concatenate([[0.0], _paper_model_events(ZENO_DELTA, ZENO_DELTA_HAT, ZENO_L,
                                                             horizon=0.01)[2]]))  # fmt: skip
    ratios = r3[1:7] / r3[:6]
    assert len(r3) >= 8 and np.ptp(ratios) < 1e-3 and ratios.max() < 0.05, r3
    accumulation = r3.sum() + r3[-1] * ratios[-1] / (1 - ratios[-1])  # the geometric tail
    assert accumulation < 0.005  # every event before t + 5 ms
    norm_upsilon_lt = np.linalg.norm(gamma[:, None] * lt, 2)
    tau_33 = 2 * np.pi * 0.5 / (0.4 * (math.sqrt(6) * 1.5 * math.exp(abs(ZENO_L[2])) + 0.5)
                                * norm_upsilon_lt / gamma.min())  # fmt: skip
    assert tau_33 > 100 * accumulation  # (33) at R3's l_i: 0.58 s


def test_the_zeno_margin_at_m_keeps_the_intervals_its_events_open():
    from formation_mj.papers.circle.metrics import zeno_margin

    times = [np.array([0.01, 0.02]), np.array([0.02])]
    bounds = [np.array([0.005, 0.05, 0.001]), np.array([0.0, 0.3])]
    scope = [np.array([True, False, True]), np.array([True, True])]  # robot 1's second: not m
    out = zeno_margin(times, bounds, 0.01, scope)
    assert out["zeno_margin_s"] == pytest.approx(0.015, abs=1e-15)  # the -0.02 one is left out
    assert out["zeno_informative_events"] == 0 and out["zeno_violations"] == 0
    assert zeno_margin(times, bounds, 0.01)["zeno_violations"] == 1


def test_each_event_knows_whether_its_robot_was_m():
    """The law's flag at each event is m = argmax_j |gamma_j delta_bar_j| of the deltas recorded
    at that sample (every sample recorded here)."""
    s = spec.load("circle-et-uniform", ["run.record_period=0.01"])
    r = run(s, "ideal", duration=3.0)
    cols = r.recording.columns
    lt = spacing_laplacian(np.array(s.law.desired_angles))
    gamma = np.sqrt(left_null_vector(lt))
    delta = cols["alpha"] / np.array(s.law.desired_angles)
    m = np.argmax(np.abs(gamma * (delta @ lt.T)), axis=1)
    flags = r.counts["event_is_m"]
    for i in range(s.robots.n):
        np.testing.assert_array_equal(flags[i], m[cols["event"][:, i]] == i)
    assert sum(f.sum() for f in flags) > 0
