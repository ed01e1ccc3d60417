"""The rerun sink: a short real run, logged to memory and saved to an .rrd read back with rerun."""

from uuid import uuid4

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr

from formation_mj import rerun_sink, runner, spec
from formation_mj.recording import RunResult, decimation


@pytest.fixture(scope="module")
def result() -> RunResult:
    return runner.run(spec.load("tvf-quadrifolium"), "ideal", duration=1.0)


@pytest.fixture(scope="module")
def chunks(result, tmp_path_factory) -> dict[str, list]:
    """Temporal chunks of the saved file, by entity path."""
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    rerun_sink.save(result, path)
    out: dict[str, list] = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        if not chunk.is_static:
            out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def column(chunks: dict[str, list], entity: str, name: str) -> tuple[np.ndarray, list]:
    """(M,) sim_time [ns] and the values of one component of an entity, sorted by time."""
    table = pa.Table.from_batches(chunks[entity])
    times = table.column("sim_time").cast(pa.int64()).to_numpy()
    order = np.argsort(times, kind="stable")
    values = table.column(name).to_pylist()
    return times[order], [values[i] for i in order]


def test_memory_recording_is_not_empty(result):
    rec = rr.RecordingStream("formation-mj-test", recording_id=uuid4())
    mem = rec.memory_recording()
    rerun_sink.log_run(result, rec, entity_root="run")
    assert mem.num_msgs() > 0
    assert len(mem.drain_as_bytes()) > 10_000


def test_saved_rrd_round_trips(result, chunks):
    k = np.arange(0, 2000, 100)  # 1 s of 0.5 ms control steps, kept every record_period 0.05 s
    np.testing.assert_array_equal(decimation(result), k)
    cols = result.recording.columns
    n = cols["front_points"].shape[1]
    expected_ns = np.arange(20) * 50_000_000
    expected = {f"/plots/error/R{i + 1}" for i in range(n)} | {
        "/plots/distance/min_pair",
        "/plots/distance/d",
        "/world/bodies",
        "/world/heading",
        "/world/front_points",
        "/world/safety",
        "/world/edges",
    }
    assert expected <= set(chunks)
    for entity in expected:
        times, _ = column(chunks, entity, "sim_time")
        np.testing.assert_array_equal(times, expected_ns, err_msg=entity)

    _, error = column(chunks, "/plots/error/R2", "Scalars:scalars")
    np.testing.assert_allclose(np.concatenate(error), cols["error"][k, 1], rtol=1e-12)

    _, points = column(chunks, "/world/front_points", "Points3D:positions")
    points = np.array(points)  # the plane at z = 0
    np.testing.assert_allclose(points[..., :2], cols["front_points"][k], atol=1e-6)
    np.testing.assert_array_equal(points[..., 2], 0.0)

    edges = result.spec.law.edges
    _, strips = column(chunks, "/world/edges", "LineStrips3D:strips")
    strips = np.array(strips)[..., :2]  # (M, E, 2 ends, xy)
    assert strips.shape == (len(k), len(edges), 2, 2)
    e = edges[2]
    np.testing.assert_allclose(strips[:, 2, 0], cols["front_points"][k, e.source - 1], atol=1e-6)
    np.testing.assert_allclose(strips[:, 2, 1], cols["front_points"][k, e.to - 1], atol=1e-6)

    _, safety = column(chunks, "/world/safety", "Ellipsoids3D:half_sizes")
    np.testing.assert_allclose(np.array(safety)[..., :2], result.spec.law.d / 2, rtol=1e-6)

    _, d = column(chunks, "/plots/distance/d", "Scalars:scalars")
    assert np.concatenate(d).tolist() == [result.spec.law.d] * len(k)


def read_rrd(path) -> tuple[dict[str, list], set[str]]:
    """An .rrd file's temporal record batches per entity, and its static entities."""
    temporal, static = {}, set()
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.is_static:
            static.add(chunk.entity_path)
        else:
            temporal.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return temporal, static


def test_circle_run_logs_its_own_entities(tmp_path):
    """Seed 000's runs: positions, the desired circle, the ring, spacing and radius series."""
    r = runner.run(spec.load("circle-et-uniform"), "ideal", duration=1.0)
    path = tmp_path / "circle.rrd"
    rerun_sink.save(r, path)
    temporal, static = read_rrd(path)
    assert {"/world/desired", "/world/paths"} <= static
    expected = {
        "/world/front_points",
        "/world/edges",
        "/plots/spacing_error/R1",
        "/plots/radius/R6",
        "/plots/events_per_record_period/R3",
    }
    assert expected <= set(temporal)
    k = decimation(r)
    _, events = column(temporal, "/plots/events_per_record_period/R3", "Scalars:scalars")
    # every event is counted once, in the record period it falls in
    assert sum(np.concatenate(events)) == r.recording.columns["event"][:, 2].sum()
    _, radius = column(temporal, "/plots/radius/R6", "Scalars:scalars")
    np.testing.assert_allclose(np.concatenate(radius), r.recording.columns["radius"][k, 5])


def test_taskspace_run_logs_arms_in_the_task_plane(tmp_path):
    """Seed 004's runs: x_0, the arms as joint polylines ending at their end effectors, the
    estimates and the error series."""
    short = ("run.control_period=0.001", "run.record_period=0.001")  # the stiff start is slow
    r = runner.run(spec.load("taskspace-case-a", short), "ideal", duration=0.002)
    path = tmp_path / "arms.rrd"
    rerun_sink.save(r, path)
    temporal, static = read_rrd(path)
    assert {"/world/desired", "/world/paths"} <= static
    expected = {"/world/arms", "/world/leader", "/world/estimates", "/plots/x_tilde/R14"}
    assert expected <= set(temporal)
    k = decimation(r)
    _, err = column(temporal, "/plots/formation_error/R7", "Scalars:scalars")
    np.testing.assert_allclose(np.concatenate(err), r.recording.columns["formation_error"][k, 6])
    _, strips = column(temporal, "/world/arms", "LineStrips3D:strips")
    last = np.asarray(strips[0][0][-1])  # robot 1's strip in the first frame, its tip
    np.testing.assert_allclose(last[:2], r.recording.columns["x"][0, 0], atol=1e-12)


def test_pause_and_go_logs_the_track_rays_light_spots_and_estimate_arcs(tmp_path):
    """Seed 003 on MuJoCo: the taped circle, the sonar's rays as the servo swept (one strip per
    position with a return), the light sensors' spots, and each follower's estimate as arcs."""
    r = runner.run(spec.load("pause-and-go-3"), "mujoco", duration=110.0)
    path = tmp_path / "pausego.rrd"
    rerun_sink.save(r, path)
    temporal, static = read_rrd(path)
    assert "/world/track" in static
    assert {"/world/sonar/rays", "/world/light_hits", "/world/estimates/R2"} <= set(temporal)
    _, strips = column(temporal, "/world/sonar/rays", "LineStrips3D:strips")
    returns = np.isfinite(r.recording.columns["beams"][..., 2]).sum()
    assert sum(len(s) for s in strips) == returns > 0
    _, spots = column(temporal, "/world/light_hits", "Points3D:positions")
    assert sum(len(s) for s in spots) == np.isfinite(r.recording.columns["lights"][..., 0]).sum()


def test_observer_run_logs_the_leader_the_square_the_graph_and_the_objectives(tmp_path):
    """Seed 002: the leader per frame and its path, the square, the ring's edges (both ways) and
    the objectives' errors, the leader where the run put it."""
    r = runner.run(spec.load("observer-square-circle"), "ideal", duration=1.0)
    path = tmp_path / "observer.rrd"
    rerun_sink.save(r, path)
    temporal, static = read_rrd(path)
    assert "/world/leader_path" in static
    expected = {"/world/leader", "/world/square", "/world/graph", "/plots/objectives/heading_error"}
    assert expected <= set(temporal)
    k = decimation(r)
    _, leader = column(temporal, "/world/leader", "Points3D:positions")
    np.testing.assert_allclose(
        np.array([p[0][:2] for p in leader]), r.recording.columns["leader"][k, :2], atol=1e-6
    )
