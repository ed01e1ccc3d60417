"""Seed 002, the reconstructed law: identities of the chained form, the observers' rate against the
spectrum of L + mu B, the linearised prediction, the first-order topology test, the batched
ideal plant against single runs, and the graphs refused."""

import json

import numpy as np
import pytest

from formation_mj import runner, spec
from formation_mj.cli import main
from formation_mj.evaluate import judge
from formation_mj.papers.observer import kernel
from formation_mj.papers.observer.law import wrap
from formation_mj.papers.observer.metrics import decay_rate
from formation_mj.papers.observer.spectrum import eigenvalues, laplacian, predict, z23_roots

EPS = np.finfo(float).eps
CIRCLE = "observer-square-circle"


def _control(poses, offsets, s0, a, pinning, zeta=None, gains=(0.0, 0.0, 0.0, 0.0), h=0.0):
    """kernel.control on one run of N robots: the states s (5, N) after it (z of the poses, the
    observers moved by h), and the command (N, 2)."""
    n = poses.shape[0]
    s = np.zeros((1, 5, n))
    if zeta is not None:
        s[0, 3:] = zeta
    command = np.empty((1, n, 2))
    one = [np.array([g], dtype=float) for g in gains]  # k_omega, k_zeta, k1, k2
    kernel.control(np.ascontiguousarray(poses[None], dtype=float), s, np.asarray(s0, float)[None],
                   np.asarray(a, float)[None], np.asarray(pinning, float)[None],
                   np.asarray(offsets, float)[None], *one, h, command, np.empty((1, 2, n)),
                   np.empty((1, 3, n)))  # fmt: skip
    return s[0], command[0]


def chained(x, y, theta, px, py) -> tuple:
    """The kernel's chained-form states (z_1, z_2, z_3) of unicycles at (x, y, theta) with
    offsets (px, py), arrays of one shape (or numbers)."""
    x, y, theta, px, py = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (x, y, theta, px, py))
    )
    shape = x.shape
    poses = np.stack([x.ravel(), y.ravel(), theta.ravel()], axis=1)
    n = len(poses)
    s, _ = _control(poses, np.stack([px.ravel(), py.ravel()]), np.zeros(5), np.zeros((n, n)),
                    np.zeros((5, n)))  # fmt: skip
    return tuple(s[q].reshape(shape) for q in range(3))


def test_chained_form_derivative_is_u1_u2_z2u1():
    """Along an arbitrary unicycle motion, dz/dt = (u_1, u_2, z_2 u_1), u_1 = omega,
    u_2 = v - omega z_3, by central differences of the exact arc motion."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, y, th = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-np.pi, np.pi)
        v, w = rng.uniform(-1, 1), rng.uniform(-2, 2)
        px, py = rng.uniform(-1, 1, 2)
        h = 1e-6

        def z_at(t, x=x, y=y, th=th, v=v, w=w, px=px, py=py):  # exact arc at constant (v, w)
            return np.array(chained(x + v / w * (np.sin(th + w * t) - np.sin(th)),
                                    y - v / w * (np.cos(th + w * t) - np.cos(th)),
                                    th + w * t, px, py))  # fmt: skip

        z = z_at(0.0)
        dz = (z_at(h) - z_at(-h)) / (2 * h)
        expected = np.array([w, v - w * z[2], z[1] * w])
        # central differences: O(h^2) truncation, O(eps |z| / h) round-off
        np.testing.assert_allclose(dz, expected, atol=10 * EPS * 10 / h)


def test_z_equals_the_leaders_at_the_place():
    """A robot at x_0 + p_i with the leader's heading has z_i = z_0, to the rounding of x_0 + p_i."""
    rng = np.random.default_rng(1)
    x0, y0, th0 = rng.uniform(-5, 5, 3)
    p = rng.uniform(-1, 1, (2, 8))
    zi = np.array(chained(x0 + p[0], y0 + p[1], np.full(8, th0), p[0], p[1]))
    z0 = np.array(chained(x0, y0, th0, 0.0, 0.0))
    np.testing.assert_allclose(zi, np.broadcast_to(z0[:, None], zi.shape), rtol=0, atol=8 * 6 * EPS)


def test_consensus_sums_and_wraps():
    """e_i = sum_j a_ij (s_i - s_j) + w_i (s_i - s_0) equals (L + W) s - W s_0 for the linear
    components (read from an observer's Euler step, zeta -= h k_zeta e, at h k_zeta = 1), and
    heading differences are wrapped (a robot at pi - d and one at -pi + d agree to 2 d, not
    2 pi - 2 d: read from omega = zeta_1 - k_omega e_1 at zeta = 0, k_omega = 1)."""
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 1, (5, 5)) * (rng.uniform(size=(5, 5)) < 0.6)
    np.fill_diagonal(a, 0)
    w = rng.uniform(0, 1, 5)
    zeta, zeta0 = rng.uniform(-1, 1, (2, 5)), rng.uniform(-1, 1, 2)
    pinning = np.zeros((5, 5))
    pinning[3] = w
    s, _ = _control(np.zeros((5, 3)), np.zeros((2, 5)), [0, 0, 0, *zeta0], a, pinning, zeta,
                    gains=(0.0, 1.0, 0.0, 0.0), h=1.0)  # fmt: skip
    e = zeta[0] - s[3]
    linear = (laplacian(a) @ zeta[0] + w * zeta[0]) - w * zeta0[0]
    np.testing.assert_allclose(e, linear, atol=1e-14)
    d = 0.1
    poses = np.array([[0.0, 0.0, np.pi - d], [0.0, 0.0, -np.pi + d]])
    _, command = _control(poses, np.zeros((2, 2)), np.zeros(5), [[0, 1.0], [1.0, 0]],
                          np.zeros((5, 2)), gains=(1.0, 0.0, 0.0, 0.0))  # fmt: skip
    np.testing.assert_allclose(-command[:, 1], [-2 * d, 2 * d], atol=1e-12)
    assert abs(wrap(np.array(np.pi))) == pytest.approx(np.pi)
    assert abs(kernel.wrap(np.pi)) == pytest.approx(np.pi)


@pytest.mark.parametrize("topology", ["ring", "complete", "cycle-allpin"])
def test_observers_converge_at_the_rate_of_l_plus_mu_b(topology):
    """The observers' error decays at k_zeta min Re eig(L + mu B) (the Euler step over h
    changes the rate by a factor -ln(1 - h r) / (h r), under 1 % here)."""
    s = spec.load(CIRCLE, [f'law.topology="{topology}"', "law.mu=0.5"])
    result = runner.run(s, "ideal", duration=30.0)
    out = judge(result)
    measured = decay_rate(result.recording.t, out.series["observer_error"])
    assert measured == pytest.approx(result.constants["rate_observer"], rel=0.03)


def test_prediction_roots_and_hurwitz():
    """The (z_2, z_3) roots solve their polynomial; a directed cycle with a weak k1 and a strong
    k2 is predicted unstable and an undirected ring never is."""
    lam = np.array([0.5, 1 + 1j, 3.0])
    roots = z23_roots(lam, 0.7, 0.4, 0.5)
    poly = roots**2 + 0.7 * lam[:, None] * roots + 0.25 * (1 + 0.4 * lam[:, None])
    np.testing.assert_allclose(poly, 0, atol=1e-12)
    cycle = spec.load(CIRCLE, ['law.topology="cycle"']).law.graph(4)
    ring = spec.load(CIRCLE).law.graph(4)
    assert predict(*cycle, 1, 2, 1, 0.1, 3.0, 0.5, 0.02)["hurwitz"] == 0.0
    for k1 in (0.1, 1.0, 10.0):
        assert predict(*ring, 1, 2, 1, k1, 3.0, 0.5, 0.02)["hurwitz"] == 1.0
    # the 20 ms Euler observer: stable while h k_zeta lambda_max(L + mu B) < 2 (lambda_max 4.34)
    assert predict(*ring, 1, 22, 1, 1, 1, 0.5, 0.02)["observer_sampled_stable"] == 1.0
    assert predict(*ring, 1, 24, 1, 1, 1, 0.5, 0.02)["observer_sampled_stable"] == 0.0
    lap = laplacian(ring[0]) + np.diag(ring[1])
    assert eigenvalues(lap).real.min() == pytest.approx(
        predict(*ring, 1, 2, 1, 1, 1, 0.5, 0.02)["lambda_min_re"]
    )


def test_predicted_instability_is_measured():
    """A gain set the linearisation calls unstable grows on the ideal plant; its stable
    neighbour converges."""
    unstable = spec.load(CIRCLE, ['law.topology="cycle"', "law.k1=0.1", "law.k2=3.0"])
    stable = spec.load(CIRCLE, ['law.topology="cycle"', "law.k1=1.0", "law.k2=0.1"])
    bad, good = (judge(runner.run(s, "ideal", duration=40.0)).metrics for s in (unstable, stable))
    assert (
        bad["hurwitz"] == 0.0 and bad["stable_measured"] == 0.0 and bad["stability_agrees"] == 1.0
    )
    assert good["hurwitz"] == 1.0 and good["stable_measured"] == 1.0


def test_doubling_the_eigenvalues_halves_the_settling_time_where_k1_dominates():
    """On the chain (every eigenvalue of L + B is 1), with k1 small enough that the (z_2, z_3)
    roots are complex (rate k1 lambda / 2) and the heading and observers fast, doubling every
    a_ij and b_i (every eigenvalue) roughly halves the settling time."""
    base = ['law.topology="chain"', "law.k1=0.4", "law.k2=0.5", "law.k_omega=3.0",
            "law.k_zeta=5.0"]  # fmt: skip
    times = []
    for weight in (1.0, 2.0):
        s = spec.load(CIRCLE, [*base, f"law.edge_weight={weight}", f"law.pin_weight={weight}"])
        m = judge(runner.run(s, "ideal", duration=60.0)).metrics
        assert m["rate_predicted"] == pytest.approx(0.2 * weight)  # k1 lambda_min / 2
        times.append(m["formation_settling_s"])
    assert 0.35 < times[1] / times[0] < 0.65, times


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        (['law.topology="custom"', "law.edges=[{ from = 1, to = 2 }]"], "law.pins"),
        (['law.topology="custom"', "law.pins=[1]", "law.edges=[{ from = 2, to = 2 }]"], "law.edges.0"),
        (['law.topology="custom"', "law.pins=[1]", "law.pins=[9]"], "law.pins.0"),
        # robot 4 hears only robot 3, robot 3 only robot 4: no path from the leader
        (['law.topology="custom"', "law.pins=[1]",
          "law.edges=[{ from = 1, to = 2 }, { from = 3, to = 4 }, { from = 4, to = 3 }]"], "law.pins"),
    ],
)  # fmt: skip
def test_graph_without_a_rooted_spanning_tree_is_one_line(sets, key, tmp_path, capsys):
    argv = ["run", CIRCLE, "--plant", "ideal", "--duration", "0.1", "--out", str(tmp_path / "o")]
    for text in sets:
        argv += ["--set", text]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err, err
    assert not (tmp_path / "o").exists()


def test_the_sweep_report_has_the_maps_the_topology_table_and_the_best_gains(tmp_path, capsys):
    out = tmp_path / "char"
    argv = ["sweep", CIRCLE, "--seeds", "1", "--duration", "6", "--out", str(out),
            "--grid", "law.topology=chain,cycle", "--grid", "law.k1=0.1,1.0",
            "--grid", "law.k2=0.3,3.0"]  # fmt: skip
    assert main(argv) == 0
    text = (out / "sweep.md").read_text()
    for heading in ("gain characterisation", "Topologies: spectrum", "agree on stability",
                    "Best gains per topology"):  # fmt: skip
        assert heading in text
    assert "| cycle | 0.181, (1.219-0.914j), (1.219+0.914j), 2.38 |" in text  # eig(L + B)
    assert (out / "characterisation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = json.loads((out / "sweep.json").read_text())["runs"]
    cycle_weak = [
        r for r in rows if r["overrides"] == ["law.topology=cycle", "law.k1=0.1", "law.k2=3.0"]
    ]
    assert cycle_weak[0]["metrics"]["hurwitz"] == 0.0  # predicted unstable, in the rows


def test_the_eights_observer_bound_is_the_consensus_lag():
    """observers-converge on the eight: the steady lag of the consensus observers behind a ramp,
    max (L + mu B)^-1 1 max |d omega_0 / dt| / k_zeta, from the file's graph and leader."""
    from formation_mj.papers.observer.reference import reference

    s = spec.load("observer-square-eight")
    a, b = s.law.graph(4)
    lag = np.linalg.solve(laplacian(a) + np.diag(s.law.mu * b), np.ones(4)).max()
    ts = np.linspace(0.0, s.law.leader.period, 80_001)
    omega = np.array([reference(s.law.leader, t)[4] for t in ts])
    bound = lag * np.abs(np.gradient(omega, ts)).max() / s.law.k_zeta
    claim = next(c for c in s.claims if c.id == "observers-converge")
    assert claim.bound == pytest.approx(bound, rel=5e-3)
