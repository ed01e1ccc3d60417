"""Faults as scenario keys: the communication layer's (links down, silent robots, vectors), the
ones between plant and law (stopped robots, faulty sensors), and bad fault tables."""

import numpy as np
import pytest

from formation_mj import spec
from formation_mj.cli import main
from formation_mj.faults import Injector
from formation_mj.network import Network
from formation_mj.observations import PointObservation
from formation_mj.runner import run
from formation_mj.schema import Faults

RING = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], dtype=bool)


def test_a_link_down_and_a_silent_robot_act_over_their_windows_only():
    faults = Faults.model_validate(
        {"links": [{"from": 1, "to": 2, "start": 0.02, "end": 0.04}],
         "robots": [{"robot": 3, "fault": "silent", "start": 0.03}]}
    )  # fmt: skip
    net = Network(RING, np.random.default_rng(0))
    net.configure(faults, 0.01)
    heard = []
    for k in range(6):  # t = 0 .. 0.05 s
        net.broadcast(k, np.ones((1, 3), dtype=bool), np.full((1, 3), float(k)))
        heard.append(net.receive(k)[0].copy())
    assert [h[1, 0] for h in heard] == [0, 1, 1, 1, 4, 5]  # 2 hears nothing of 1 in [0.02, 0.04)
    assert [h[0, 2] for h in heard] == [0, 1, 2, 2, 2, 2]  # 3 silent from 0.03 s on
    assert net.cut.tolist() == [[0, 2, 0]]
    assert net.transmissions.tolist() == [[6, 6, 3]]  # a silent robot's sends are not counted


def test_vector_messages_and_priming():
    net = Network(RING, np.random.default_rng(0), delay=2)
    values = np.arange(6.0).reshape(1, 3, 2)
    net.prime(values)
    assert net.receive(0)[0, 0, 1].tolist() == [2.0, 3.0] and net.delivered.sum() == 0
    net.broadcast(0, np.ones((1, 3), dtype=bool), values + 10)
    assert net.receive(1)[0, 0, 1].tolist() == [2.0, 3.0]  # still late
    assert net.receive(2)[0, 0, 1].tolist() == [12.0, 13.0]


def test_a_faulty_sensor_offsets_what_the_law_reads_and_a_stopped_robot_gets_zero():
    faults = Faults.model_validate(
        {"robots": [{"robot": 2, "fault": "sensor", "bias": [0.5, -0.25], "start": 1.0},
                    {"robot": 1, "fault": "stopped", "end": 2.0}]}
    )  # fmt: skip
    inj = Injector([faults], 0.01, [np.random.default_rng(0)])
    obs = PointObservation(np.zeros((1, 2, 2)), np.zeros((1, 2, 2)))
    assert inj.sense(0.5, obs) is obs
    seen = inj.sense(1.0, obs)
    assert seen.positions.tolist() == [[[0, 0], [0.5, -0.25]]] and not obs.positions.any()
    assert inj.command(1.99, np.ones((1, 2, 2))).tolist() == [[[0, 0], [1, 1]]]
    assert inj.command(2.0, np.ones((1, 2, 2))).tolist() == [[[1, 1], [1, 1]]]


def test_the_recording_keeps_the_truth_and_the_fault_acts_from_its_start():
    """A sensor bias from t = 1 s: the run is the fault-free one up to and including the first
    faulty sample (the position there was made before the law read it wrong), different after."""
    sets = ["faults.robots=[{robot = 2, fault = 'sensor', bias = [3.0, 0.0], start = 1.0}]"]
    clean = run(spec.load("circle-et-uniform"), "ideal", duration=2.0)
    faulty = run(spec.load("circle-et-uniform", sets), "ideal", duration=2.0)
    t = clean.recording.t
    a, b = clean.recording.columns["positions"], faulty.recording.columns["positions"]
    np.testing.assert_array_equal(a[t <= 1.0], b[t <= 1.0])
    assert np.abs(a[t > 1.05] - b[t > 1.05]).max() > 0


def test_a_stopped_robot_does_not_move():
    r = run(spec.load("tvf-quadrifolium-blocked"), "ideal", duration=0.2)
    poses = r.recording.columns["poses"]
    np.testing.assert_array_equal(poses[:, 3], np.broadcast_to(poses[0, 3], poses[:, 3].shape))
    assert np.abs(poses[-1, 4] - poses[0, 4]).max() > 0  # the leader moves


@pytest.mark.parametrize(
    ("name", "override", "key"),
    [
        ("circle-et-uniform", "faults.robots=[{robot = 7, fault = 'stopped'}]", "faults.robots.0.robot"),
        ("circle-et-uniform", "faults.links=[{from = 1, to = 1}]", "faults.links.0.to"),
        ("circle-et-uniform", "faults.links=[{from = 1, to = 2, start = 5.0, end = 1.0}]",
         "faults.links.0.end"),
        ("circle-et-uniform", "faults.robots=[{robot = 1, fault = 'stopped', bias = [1.0, 0.0]}]",
         "bias"),
        ("circle-et-uniform", "faults.jitter=0.1", "faults.jitter"),
        ("taskspace-case-a", "faults.robots=[{robot = 1, fault = 'stopped'}]", "faults.robots.0.fault"),
        ("taskspace-case-a", "faults.loss=0.1", "faults"),
    ],
)  # fmt: skip
def test_bad_fault_tables_exit_2_naming_the_key(name, override, key, capsys, tmp_path):
    out = tmp_path / "run"
    argv = [
        "run",
        name,
        "--plant",
        "ideal",
        "--duration",
        "0.01",
        "--set",
        override,
        "--out",
        str(out),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert key in err and err.count("\n") == 1, err
    assert not out.exists()


def _row(loss: float, seed: int, passed, margin, error=None) -> dict:
    claims = [] if error else [{"id": "kept", "passed": passed, "margin": margin}]
    return {"overrides": [f"faults.loss={loss}"], "seed": seed, "error": error, "claims": claims}


def test_degradation_curves_count_errors_as_failures_and_find_the_break_points(tmp_path):
    from formation_mj import degradation

    rows = [
        _row(0.0, 0, True, 0.3), _row(0.0, 1, True, 0.1),
        _row(0.2, 0, True, 0.05), _row(0.2, 1, False, -0.1),
        _row(0.4, 0, False, -0.2), _row(0.4, 1, None, None, error="diverged"),
    ]  # fmt: skip
    c = degradation.curves(rows, "faults.loss")["kept"]
    assert c["x"].tolist() == [0.0, 0.2, 0.4]
    assert c["pass_rate"].tolist() == [1.0, 0.5, 0.0]  # the diverged run fails
    np.testing.assert_allclose(c["median"], [0.2, -0.025, -0.2])
    assert c["worst"].tolist() == [0.1, -0.1, -0.2] and c["errors"].tolist() == [0, 0, 1]
    assert degradation.break_point(c, 1.0) == 0.2 and degradation.break_point(c, 0.5) == 0.4
    lines = degradation.section(rows, ["faults.loss=0,0.2,0.4"], tmp_path)
    assert "| kept | 0.2 | 0.4 |" in lines
    assert (tmp_path / "degradation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert degradation.section(rows, ["a=1", "b=2"], tmp_path) == []  # two axes: no curve


def test_the_claims_judge_the_truth_and_the_law_acts_on_what_it_heard_or_sensed():
    """Seed 000 under a sensor bias: the law's own alpha is off, the claims' spacing is the true
    one. Seed 001 under a delay or a sensor bias: the law's error (from stale neighbours, or its
    own wrong pose) is not the formation's true error. Without faults they are the same numbers,
    to the bit."""
    from formation_mj.evaluate import judge
    from formation_mj.papers.circle.law import ccw_angles
    from formation_mj.papers.circle.metrics import signals

    bias = ["faults.robots=[{robot = 2, fault = 'sensor', bias = [3.0, 0.0]}]"]
    for sets, same in (((), True), (bias, False)):
        r = run(spec.load("circle-et-uniform", sets), "ideal", duration=0.5)
        cols, law = r.recording.columns, r.spec.law
        true_alpha = ccw_angles(cols["positions"] - np.array(law.target))
        spacing = np.abs(true_alpha - np.array(law.desired_angles)).max(axis=1)
        np.testing.assert_array_equal(signals(r)["spacing_error"], spacing)
        assert np.array_equal(cols["alpha"], true_alpha) is same
    from formation_mj.papers.tvf.metrics import true_errors

    sensor = ["faults.robots=[{robot = 2, fault = 'sensor', bias = [0.2, 0.0]}]"]
    for sets in ((), ["faults.delay=20"], sensor):
        o = judge(run(spec.load("tvf-quadrifolium", sets), "mujoco", duration=3.0))
        cols = o.result.recording.columns
        truth = true_errors(o.result)  # from the recorded poses
        np.testing.assert_array_equal(o.series["formation_error"], np.delete(truth, 4, 1).max(1))
        # the law's error, from the poses it sensed: the truth unless the sensor lies
        assert np.array_equal(cols["error"], truth) is (sets != sensor)
        stale = np.abs(cols["error"] - cols["error_heard"]).max()  # from what it heard
        late = sets == ["faults.delay=20"]
        assert stale > 0.01 if late else stale < 1e-12  # stale by 0.2 s: centimetres
