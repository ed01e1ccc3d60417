"""Bad input, as a new user types it: every case is refused with one line naming the file (or flag)
and the key, exit status 2, no traceback, and nothing written anywhere.

A corpus of hand-written cases (files, overrides, flags, destinations) and a property-based fuzz
(hypothesis) of overrides and corrupted files over every built-in scenario, all through the CLI's
entry point in this process.
"""

import contextlib
import math
import os
import tempfile
from pathlib import Path

import pytest
from conftest import dump_toml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_mj.cli import main
from formation_mj.spec import builtin_names, read_tables, resolve

RUN = ["run", "--plant", "ideal", "--duration", "0.1"]  # the scenario goes after "run"
NAMES = builtin_names()


def _raw(name: str) -> dict:
    """A built-in scenario's tables, a file that extends another merged with it."""
    return read_tables(resolve(name))


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def refused(argv: list[str], folder: Path, capsys) -> str:
    """Run the CLI in ``folder``; assert one line, status 2, nothing written. Returns the line."""
    before = _tree(folder)
    builtins = {p: p.stat().st_mtime_ns for p in map(resolve, NAMES)}
    with contextlib.chdir(folder):
        status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2, f"{argv}: status {status}\n{out[-500:]}\n{err[-2000:]}"
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("formation-mj: "), (argv, err)
    assert "Traceback" not in err and out == "", (argv, out)
    assert _tree(folder) == before, (argv, _tree(folder) ^ before)
    assert {p: p.stat().st_mtime_ns for p in builtins} == builtins
    return lines[0]


# --- files -----------------------------------------------------------------------------------

TVF_TEXT = resolve("tvf-quadrifolium").read_text(encoding="utf-8")


def _files() -> dict[str, bytes]:
    raw = _raw("tvf-quadrifolium")
    cases = {
        "latin1.toml": ("# é\n" + TVF_TEXT).encode("latin-1"),
        "utf16.toml": TVF_TEXT.encode("utf-16"),
        "utf16le.toml": TVF_TEXT.encode("utf-16-le"),
        "binary.toml": bytes(range(256)) * 4,
        "nul.toml": b'name = "a\x00b"\n',
        "empty.toml": b"",
        "unclosed.toml": b"name = [unclosed\n",
        "truncated.toml": TVF_TEXT.encode()[: len(TVF_TEXT) // 3],
        "duplicate.toml": (TVF_TEXT + '\nname = "again"\n').encode(),
    }
    for name in NAMES:  # every required table missing, an unknown one, an unknown key in each
        r = _raw(name)
        for table in ("paper", "run", "robots", "law"):
            cut = {k: v for k, v in r.items() if k != table}
            cases[f"{name}-no-{table}.toml"] = dump_toml(cut).encode()
            extra = {**r, table: {**r[table], "unknown_key": 1}}
            cases[f"{name}-unknown-in-{table}.toml"] = dump_toml(extra).encode()
        cases[f"{name}-unknown-table.toml"] = dump_toml({**r, "extra": {"a": 1}}).encode()
        cases[f"{name}-plants-empty.toml"] = dump_toml({**r, "plants": []}).encode()
        cases[f"{name}-law-kind.toml"] = dump_toml({**r, "law": {**r["law"], "kind": "x"}}).encode()
    cases["law-not-a-table.toml"] = dump_toml({**raw, "law": 3}).encode()
    return cases


FILES = _files()


@pytest.mark.parametrize("name", sorted(FILES))
def test_bad_file(name, tmp_path, capsys):
    path = tmp_path / name
    path.write_bytes(FILES[name])
    line = refused([*RUN[:1], str(path), *RUN[1:], "--out", "o"], tmp_path, capsys)
    assert str(path) in line


def test_not_a_file(tmp_path, capsys):
    (tmp_path / "folder.toml").mkdir()
    for target in ("folder.toml", "missing.toml", "no-such-scenario"):
        assert target in refused([*RUN[:1], target, *RUN[1:]], tmp_path, capsys)


# --- overrides -------------------------------------------------------------------------------

OVERRIDES = [
    # non-finite and absurd numbers, each with its bound from the problem
    "run.duration=1e308",
    "run.duration=nan",
    "run.duration=inf",
    "run.duration=-1.0",
    "run.duration=0",
    "run.control_period=1e-300",
    "run.control_period=0",
    "run.control_period=nan",
    "run.record_period=1e-9",
    "run.seed=-1",
    "run.seed=1.5",
    "law.radius=1e300",
    "law.radius=inf",
    "law.phi=1e308",
    "law.phi=-0.4",
    "law.k_r=nan",
    "law.sigma=1.0",
    "law.rho=1.0",
    "law.rho=1e300",
    "law.desired_angles=[]",
    "law.desired_angles=[1.0]",
    "law.target=[0.0]",
    "law.target=[nan, 0.0]",
    'law.trigger="sometimes"',
    "law.a=10.0",
    "robots.random.count=0",
    "robots.random.count=1000000000",
    "robots.random.count=2.5",
    "robots.random.radius_max=1e300",
    "robots.random.radius_min=-1.0",
    "robots.random.min_separation=inf",
    'robots.model="nonexistent"',
    "plants=[]",
    'plants=["real"]',
    "tags=3",
    "claims.0.bound=nan",
    "claims.0.after=1e9",
    'claims.0.check="sometimes"',
    'law.kind="tvf"',
    "law.kind=3",
    "law=3",
    "run=[]",
    "robots.initial_poses.0.0=1.0",  # circle-et-uniform draws its poses: no initial_poses
]
TVF_OVERRIDES = [
    "law.k_f=0",
    "law.k_f=-2",
    "law.k_m=true",
    'law.k_m="2"',
    "law.leader=5.0",
    "law.leader=0",
    "law.leader=99",
    "law.d=1e300",
    "law.mu_amplitude=1.0",
    "law.edges=[]",
    "law.edges.0.from=99",
    "law.edges.0.to=0",
    "law.edges.0.c=[1.0]",
    "law.edges.5.from=2",
    "law.edges.0.from=9223372036854775807",
    "law.quadrifolium_period=0",
    "robots.initial_poses=[]",
    "robots.initial_poses.0=[1.0, 2.0]",
    "robots.initial_poses.0.0=nan",
    "robots.initial_poses.0.0=1e300",
    "robots.initial_poses.99.0=1.0",
    "robots.jitter=-0.1",
    "robots.jitter=inf",
    "robots.front_point=0",
    "robots.disturbance_bound=0.5",
    "run.plant_periods.mujoco=0.005",
    "run.plant_periods.real=0.01",
    'claims.0.signal="nothing"',
    'published.0.metric="nothing"',
    "law.gain=3",
    "law.k_f.x=1",
    "nothing.at.all=1",
]
ARM_OVERRIDES = [
    "robots.disturbance_bound=-1.0",
    "robots.disturbance_bound=nan",
    "robots.models=[]",
    'robots.models.0="nonexistent"',
    "robots.initial_q.0=[0.1]",
    "robots.initial_q=[]",
    "law.masters=0",
    "law.masters=99",
    "law.pinning=[]",
    "law.K=0",
    "law.K=1e300",
    "law.estimator_step=0",
    "law.estimator_step=1e-300",
    "law.rtol=nan",
    'law.controller="analog"',
    "law.edges=[]",
]
PAUSEGO_OVERRIDES = [
    "robots.track.sonar.range=1.4",  # r_v >= 2R: no visibility cone
    "robots.track.sonar.range=2.5",
    "robots.track.sonar.near=1.0",
    "robots.track.sonar.miss=1.0",
    "robots.track.sonar.noise=-0.01",
    "robots.track.spacing=[0.05, 0.1]",  # below phi_v, which unseen raises it to
    "robots.track.spacing=[1.6, 3.0]",  # two gaps of 3 rad and a third do not fit
    "robots.track.spacing=[2.0, 1.0]",
    "robots.track.count=2",
    "robots.track.count=0",
    "robots.track.radius=0",
    "robots.track.leaves=[{ robot = 9, iteration = 1 }]",
    "robots.track.stalls=[{ robot = 1, iteration = -1 }]",
    "robots.track.leaves=[{ robot = 2, iteration = 1 }, { robot = 3, iteration = 1 }]",
    "robots.initial_poses=[[0.0, 0.0, 0.0]]",
    "law.p=0",  # p < 1
    "law.p=2.5",
    "law.c=0",  # c <= 0
    "law.c=-0.2",
    "law.omega_ref=3.0",  # a move of pi or more
    "law.step=2.0",  # the period is not p steps
    "law.epsilon=0",
    "run.trials=0",
]
OBSERVER_OVERRIDES = [
    "law.k1=0",  # every gain of the reconstruction but k2 must be positive
    "law.k1=-1.0",
    "law.k_omega=0",
    "law.k_zeta=-2.0",
    "law.mu=0",
    "law.k2=-0.5",
    "law.k3=1.0",  # no such gain
    "law.rho=1.0",  # rho_i has no role in the reconstruction, so no key
    "law.k1=abc",  # a grid value that is not a number
    "law.topology=tree",
    "law.offsets=[[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]",  # centroid not at (0, 0)
    "law.offsets=[[0.5, 0.5], [-0.5, -0.5]]",
    "law.edges=[{ from = 1, to = 2 }]",  # edges and pins belong to topology = custom
    "law.pins=[1]",
    "law.leader.path=spiral",
    "law.leader.turn_rate=0.0",
    "law.leader.size=3.0",  # the eight's key, on the circle: refused, not ignored
    "law.edge_weight=0",
    "law.pin_weight=-1.0",
]
CASES = (
    [("circle-et-uniform", o) for o in OVERRIDES]
    + [("observer-square-circle", o) for o in OBSERVER_OVERRIDES]
    + [("pause-and-go-3", o) for o in PAUSEGO_OVERRIDES]
    + [("pause-and-go-5", "robots.track.spacing=[0.1, 1.0]")]  # robots start overlapping
    + [("tvf-quadrifolium", o) for o in TVF_OVERRIDES]
    + [("taskspace-case-a", o) for o in ARM_OVERRIDES]
)


@pytest.mark.parametrize(("name", "override"), CASES)
def test_bad_override(name, override, tmp_path, capsys):
    plant = ["--plant", "mujoco"] if "periods.mujoco" in override else []  # checked where used
    argv = [*RUN[:1], name, *RUN[1:], *plant, "--set", override, "--out", "o"]
    line = refused(argv, tmp_path, capsys)
    key = override.partition("=")[0]
    assert f"--set {override}" in line or key in line, line  # the override, or its key, is named


# --- flags and destinations --------------------------------------------------------------------

FLAGS = (
    [
        ["run", "circle-et-uniform", "--duration", d]
        for d in ("nan", "inf", "-inf", "1e15", "0", "-1", "abc", "1e-9", "")
    ]
    + [["run", "circle-et-uniform", "--seed", s] for s in ("-1", "1.5", "abc", str(2**64))]
    + [
        ["run", "circle-et-uniform", "--plant", "real"],
        ["sweep", "pause-and-go-3", "--plant", "ideal", "--grid", "run.trials=1,2"],
        ["sweep", "pause-and-go-3", "--plant", "ideal", "--set", "run.trials=3"],
        ["run", "taskspace-case-a", "--plant", "ideal", "--duration", "0.001"],
        ["run", "circle-et-uniform", "--set", "="],
        ["run", "circle-et-uniform", "--set", "law.k_r"],
        ["run", "circle-et-uniform", "--set", "=1"],
        ["run", "circle-et-uniform", "--unknown-flag"],
        ["run"],
        ["walk", "circle-et-uniform"],
        [],
        ["bench", "--suite", "no-such-tag"],
        ["bench", "--suite", "front-point", "--workers", "-1"],
        ["bench", "--suite", "front-point", "--workers", "0"],
        ["bench", "--suite", "front-point", "--workers", "two"],
        ["bench", "--suite", "front-point", "--duration", "nan"],
        ["bench", "--suite", "front-point", "--duration", "1e15"],
        ["bench", "--suite", "front-point", "--out", ""],
        ["sweep", "circle-et-uniform", "--workers", "-1"],
        ["sweep", "circle-et-uniform", "--seeds", "0"],
        ["sweep", "circle-et-uniform", "--seeds", "-3"],
        ["sweep", "circle-et-uniform", "--seeds", "1000000000"],
        ["sweep", "circle-et-uniform", "--seed-start", "-1"],
        ["sweep", "circle-et-uniform", "--duration", "inf"],
        ["sweep", "circle-et-uniform", "--grid", "law.sigma"],
        ["sweep", "circle-et-uniform", "--grid", "=1,2"],
        ["sweep", "circle-et-uniform", "--grid", "law.sigma=0.5,2.0"],
        ["sweep", "circle-et-uniform", "--grid", "law.nothing=1,2"],
        ["sweep", "circle-et-uniform", "--resume"],
        ["sweep", "circle-et-uniform", "--plant", "real"],
        ["sweep", "tvf-quadrifolium", "--seeds", "4"],
        ["sweep", "circle-et-uniform", "--grid", "run.duration=0.001,10"],
        [
            "sweep",
            "circle-et-uniform",
            "--duration",
            "0.05",
            "--grid",
            "run.control_period=0.01,0.1",
        ],
        ["run", "a" * 300],
        ["run", "circle-et-uniform", "--plant", "ideal", "--out", "/tmp/" + "b" * 300],
        ["run", "circle-et-uniform", "--plant", "ideal", "--rerun", "/tmp/" + "c" * 300 + ".rrd"],
        ["run", "circle-et-uniform", "--plant", "ideal", "--out", "/proc"],
        # on the default plant (MuJoCo), checked when its scene is built, before the run
        ["run", "tvf-quadrifolium", "--set", "run.control_period=0.005", "--duration", "0.1"],
        ["run", "tvf-quadrifolium", "--set", "robots.model=arena", "--duration", "0.1"],
        ["run", "tvf-quadrifolium", "--set", "robots.initial_poses.1=[-1.4, 0.5, -1.5708]"],
        ["run", "tvf-quadrifolium", "--duration", "0.001"],
        ["run", "tvf-quadrifolium", "--rerun", "/no/such/folder/x.rrd", "--duration", "0.1"],
    ]
)


@pytest.mark.parametrize("argv", FLAGS, ids=" ".join)
def test_bad_flag(argv, tmp_path, capsys):
    out = ["--out", "o"] if argv and argv[0] in ("run", "sweep") and "--out" not in argv else []
    refused([*argv, *out], tmp_path, capsys)


def _destinations(tmp: Path) -> list[list[str]]:
    (tmp / "a-file").write_text("mine")
    (tmp / "thesis").mkdir()
    (tmp / "thesis" / "chapter1.tex").write_text("years of work")
    ours = tmp / "ours"  # an earlier output with a foreign file dropped in
    ours.mkdir()
    (ours / ".formation-mj").write_text("summary.json")
    (ours / "summary.json").write_text("{}")
    (ours / "notes.txt").write_text("mine")
    legacy = tmp / "legacy"  # summary.json alone no longer makes a folder ours
    legacy.mkdir()
    (legacy / "summary.json").write_text("{}")
    (legacy / "thesis.tex").write_text("mine")
    (tmp / "link-to-thesis").symlink_to(tmp / "thesis")
    (tmp / "notes.rrd").write_text("not a recording")
    run = ["run", "circle-et-uniform", "--plant", "ideal", "--duration", "0.1"]
    cases = [
        [*run, "--out", d]
        for d in (
            "",
            " ",
            "a-file",
            "thesis",
            "ours",
            "legacy",
            "link-to-thesis",
            ".",
            "/",
            os.path.expanduser("~"),
            "/proc/x",
            "/proc/x/y",
            "a-file/sub",
        )
    ]
    cases += [
        [*run, "--rerun", r]
        for r in ("", ".", "thesis", "a-file", "notes.rrd", "/proc/x.rrd", "no/such/x.rrd")
    ]
    bench = ["bench", "--suite", "front-point", "--duration", "0.1"]
    cases += [[*bench, "--out", d] for d in ("thesis", "a-file", "ours", "/proc/x")]
    sweep = ["sweep", "circle-et-uniform", "--seeds", "2", "--duration", "0.1"]
    cases += [[*sweep, "--out", d] for d in ("thesis", "a-file", "ours", "/proc/x")]
    return cases


DESTINATIONS = _destinations(Path(tempfile.mkdtemp(prefix="formation-mj-dest-")))


@pytest.mark.parametrize("k", range(len(DESTINATIONS)))
def test_bad_destination_is_refused_before_anything_runs(k, tmp_path, capsys):
    argv = DESTINATIONS[k]
    _destinations(tmp_path)
    refused(argv, tmp_path, capsys)
    assert (tmp_path / "thesis" / "chapter1.tex").read_text() == "years of work"
    assert (tmp_path / "ours" / "notes.txt").read_text() == "mine"


def test_the_corpus_is_large():
    """The issue's count: 160 malformed inputs (files, overrides, flags, destinations)."""
    assert len(FILES) + 3 + len(CASES) + len(FLAGS) + len(DESTINATIONS) >= 200


# --- fuzz ------------------------------------------------------------------------------------


def _leaves(node, path=()):
    """(dotted key, value) of every scalar in a scenario's raw tree."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _leaves(v, (*path, str(k)))
    else:
        yield ".".join(path), node


LEAVES = {name: [kv for kv in _leaves(_raw(name)) if kv[0] != "notes"] for name in NAMES}
# values that no numeric key accepts (strict types, finite, within 1e6) ...
NOT_A_NUMBER = ["nan", "inf", "-inf", "1e300", "-1e300", '"text"', "true", "[]", "{ x = 1 }"]
# ... and none that a text key accepts
NOT_A_TEXT = ["3", "2.5", "true", "[]", "{ x = 1 }", "nan"]


@st.composite
def bad_override(draw):
    name = draw(st.sampled_from(NAMES))
    key, value = draw(st.sampled_from(LEAVES[name]))
    if isinstance(value, bool):
        bad = draw(st.sampled_from(["3", '"yes"', "[]", "nan"]))
    elif isinstance(value, int | float):
        bad = draw(st.sampled_from(NOT_A_NUMBER))
    else:
        bad = draw(st.sampled_from(NOT_A_TEXT))
    return name, f"{key}={bad}"


@st.composite
def unknown_key(draw):
    name = draw(st.sampled_from(NAMES))
    key, _ = draw(st.sampled_from(LEAVES[name]))
    cut = draw(st.integers(0, key.count(".")))
    head = key.split(".")[:cut]
    tail = draw(st.from_regex(r"zz_[a-z]{1,6}", fullmatch=True))
    return name, ".".join([*head, tail]) + "=1"


@st.composite
def corrupted_file(draw):
    name = draw(st.sampled_from(NAMES))
    text = resolve(name).read_bytes()
    at = draw(st.integers(0, len(text)))
    junk = draw(st.sampled_from([b"\xff", b"\xc3", b"\x80", b"\xed\xa0\x80", b"\xfe\xff"]))
    return name, text[:at] + junk + text[at:]


def _fuzz_once(argv: list[str], capsys) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        refused(argv, Path(tmp), capsys)


FUZZ = settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=True,
)


@FUZZ
@given(case=st.one_of(bad_override(), unknown_key()))
def test_fuzz_overrides(case, capsys):
    name, override = case
    _fuzz_once([*RUN[:1], name, *RUN[1:], "--set", override, "--out", "o"], capsys)


@FUZZ
@given(case=corrupted_file())
def test_fuzz_corrupted_files(case, capsys):
    name, data = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{name}.toml"
        path.write_bytes(data)
        line = refused([*RUN[:1], str(path), *RUN[1:], "--out", "o"], Path(tmp), capsys)
        assert "not UTF-8" in line


def test_bounds_follow_from_the_schema():
    """The fuzz's 'absurd' values are beyond the schema's MAGNITUDE, and its 'normal' ones not."""
    from formation_mj.schema import MAGNITUDE

    assert MAGNITUDE < 1e300 and math.isfinite(MAGNITUDE)
    assert all(
        abs(v) <= MAGNITUDE
        for leaves in LEAVES.values()
        for _, v in leaves
        if isinstance(v, int | float) and not isinstance(v, bool) and not _.endswith("seed")
    )


def test_a_bad_grid_point_is_named_as_the_grid(tmp_path, capsys):
    """A grid value the scenario refuses is --grid's, an override beside it --set's."""
    argv = ["sweep", "circle-et-uniform", "--seeds", "2", "--grid", "faults.loss=0,1.5"]
    assert "(--grid faults.loss=1.5): faults.loss:" in refused(argv, tmp_path, capsys)
    argv = [*argv[:-1], "faults.loss=0,0.5", "--set", "faults.delay=-1"]
    assert "(--set faults.delay=-1): faults.delay:" in refused(argv, tmp_path, capsys)
