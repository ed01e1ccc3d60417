"""Every registered paper keeps the registry's contract, and a new paper needs no generic change:
a toy fourth paper (tests/toy_paper: law, metrics, kind) registers and runs end to end."""

import importlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import TOY

from formation_mj import spec
from formation_mj.check import BLOCKED, leaves, toml_value
from formation_mj.cli import main
from formation_mj.evaluate import judge, names
from formation_mj.kinds import PaperKind
from formation_mj.metrics import common
from formation_mj.registry import PAPERS, Registry
from formation_mj.runner import run

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "formation_mj"
# the shortest run that leaves every series and metric defined (seed 004's stiff start is slow:
# two control periods of 1 ms; seed 003's iterations are 55 s: two of them)
SHORT = {"taskspace": 0.002, "pausego": 110.0}
SHORT_SET = {"taskspace": ("run.control_period=0.001", "run.record_period=0.001")}


def first_scenario(kind: str) -> str:
    return next(n for n in spec.builtin_names() if spec.load(n).law.kind == kind)


@pytest.fixture(scope="module", params=sorted(PAPERS))
def outcome(request):
    """A short run of every registered paper on its ideal plant."""
    s = spec.load(first_scenario(request.param), SHORT_SET.get(request.param, ()))
    return judge(run(s, "ideal", duration=SHORT.get(request.param, 0.5)))


def test_every_paper_has_scenarios_and_a_unique_name():
    kinds = {spec.load(n).law.kind for n in spec.builtin_names()}
    assert kinds == set(PAPERS)
    with pytest.raises(ValueError, match="registered already"):
        Registry(*PAPERS.values(), PAPERS["circle"])


def test_series_metrics_and_constants_are_the_ones_declared(outcome):
    paper = PAPERS[outcome.result.spec.law.kind]
    series, metrics = names(outcome.result.spec)  # a task's own beside the paper's
    assert set(outcome.series) == series and series >= paper.signal_names
    assert set(outcome.metrics) == metrics and metrics >= paper.metric_names | common.produces
    assert set(outcome.result.constants) == set(paper.constants)
    assert set(outcome.result.recording.columns) >= {paper.points, "demand_ratio"}
    points = outcome.result.recording.columns[paper.points]
    assert points.shape[1:] == (outcome.result.spec.robots.n, 2)


def test_report_shows_the_papers_rows_tables_and_figures(outcome, tmp_path):
    """A scenario's section, and its figures drawn with one column per plant (two here)."""
    from formation_mj import report

    paper = PAPERS[outcome.result.spec.law.kind]
    assert report.write([[outcome, outcome]], tmp_path, "test") is outcome.passed
    md = (tmp_path / "report.md").read_text()
    assert f"## {outcome.result.spec.name}:" in md
    for label, keys in paper.report_rows:
        shown = any(np.isfinite(outcome.metrics[k]) for k in keys)
        assert (label.replace("|", "\\|") in md) == shown, label
    if paper.report_tables is not None:
        for line in paper.report_tables([[outcome, outcome]]):  # the groups written
            assert line in md
    runs = json.loads((tmp_path / "report.json").read_text())["scenarios"][0]["runs"]
    assert runs[0]["metrics"].keys() == outcome.metrics.keys()
    name, module = outcome.result.spec.name, paper.figures
    for png in importlib.import_module(module).FIGURES if module else ():
        assert f"({name}-{png}.png)" in md  # the figures sit beside the report, linked from it
        assert (tmp_path / f"{name}-{png}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", spec.builtin_names())
def test_every_key_round_trips_through_set(name):
    """Setting every key of a scenario to its own value, written as a user writes it after --set,
    gives the same scenario."""
    raw = spec.read_tables(spec.resolve(name))  # a file that extends another: merged
    overrides = [f"{k}={toml_value(v)}" for k, v in leaves(raw) if k != "law.kind"]
    assert len(overrides) > 20
    assert spec.load(name, overrides).model_dump() == spec.load(name).model_dump()


def test_laws_need_no_simulator_and_no_schema():
    laws = sorted(p.parent.name for p in (PACKAGE / "papers").glob("*/law.py"))
    assert set(laws) == set(PAPERS)
    modules = [f"formation_mj.papers.{p}.law" for p in laws]
    done = subprocess.run([sys.executable, "-c", BLOCKED, *modules], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # and the check is real: a module that needs one of them fails under it
    done = subprocess.run(
        [sys.executable, "-c", BLOCKED, "formation_mj.schema"], capture_output=True
    )
    assert done.returncode != 0


GENERIC = [
    "claims", "cli", "evaluate", "formatting", "geometry", "graph", "kinds", "leaders", "metrics",
    "network", "observations", "outputs", "plots", "recording", "report", "rerun_sink", "runner",
    "schema", "spec", "sweep", "plants/__init__", "plants/base", "plants/mobile", "plants/arms",
    "plants/scene",
]  # fmt: skip


@pytest.mark.parametrize("module", GENERIC)
def test_generic_modules_name_no_paper(module):
    text = (PACKAGE / f"{module}.py").read_text()
    assert "formation_mj.papers" not in text
    for name in PAPERS:
        assert f'"{name}"' not in text, name


# --------------------------------------------------------------------------- a fourth paper


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy paper registered for this test only, and its scenario file."""
    kind = importlib.import_module("toy_paper.kind").KIND
    assert isinstance(kind, PaperKind)
    monkeypatch.setitem(PAPERS._kinds, kind.name, kind)
    path = tmp_path / "toy-consensus.toml"
    path.write_text(TOY)
    return path


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_a_new_paper_runs_end_to_end(toy, tmp_path, capsys, plant):
    out = tmp_path / "out"
    assert main(["run", str(toy), "--plant", plant, "--out", str(out)]) == 0
    assert "agrees" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    (claim,) = summary["claims"]
    assert claim["passed"] is True
    assert summary["metrics"]["rate"] == pytest.approx(2.0)  # k lambda_2 of the ring of four
    assert sorted(p.name for p in out.iterdir()) == [
        ".formation-mj",
        "summary.json",
        "trajectory.npz",
    ]
    assert (out / ".formation-mj").read_text().split() == ["summary.json", "trajectory.npz"]
    traj = np.load(out / "trajectory.npz")
    assert traj["place_error"].shape == (80, 4)
    if plant == "ideal":
        # sampled at h, the slowest modes shrink by (1 - h k lambda_2) a step; the next mode
        # (lambda_4 = 4) is (0.96 / 0.98)^300 = 0.2 % of them after 3 s
        last = traj["place_error"].max(axis=1)
        ratio = last[-1] / last[-21]  # one second, 100 steps of 0.01 s
        assert ratio == pytest.approx((1 - 0.01 * 2.0) ** 100, rel=1e-2)


def test_a_new_papers_bad_key_is_one_line(toy, capsys):
    bad = toy.with_name("bad.toml")
    bad.write_text(TOY.replace("gain = 1.0", "gain = 1.0\nspeed = 2.0"))
    assert main(["run", str(bad), "--plant", "ideal"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "law.speed: unknown key" in err
    bad.write_text(TOY.replace('kind = "consensus"', 'kind = "consensos"'))
    assert main(["run", str(bad)]) == 2
    assert "law.kind: unknown law kind 'consensos'" in capsys.readouterr().err


def test_figures_thin_long_lines_without_losing_a_peak():
    import numpy as np

    from formation_mj.plots import envelope

    t = np.arange(100_003.0)
    y = np.sin(t / 50) + 5 * (t == 777) - 7 * (t == 5555)
    tt, yy = envelope(t, y)
    assert len(tt) <= 2 * 2000 + 3 < len(t)
    assert (yy.max(), yy.min()) == (y.max(), y.min())  # every bucket's extremes are kept
    assert (np.diff(tt) > 0).all() and tt[0] == 0 and tt[-1] == t[-1]
    np.testing.assert_array_equal(yy, y[tt.astype(int)])
    short = np.arange(10.0)
    assert envelope(short, short)[0] is short  # a short line is drawn as it is


def test_each_registry_line_names_its_own_paper():
    for name in PAPERS:
        assert PAPERS[name].name == name
        assert PAPERS[name].config is PAPERS.config(name)
        assert PAPERS.config(name).model_fields["kind"].annotation.__args__ == (name,)
