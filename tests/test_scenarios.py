"""Invariants over every registered scenario, and each one end to end at reduced length."""

import json

import mujoco
import numpy as np
import pytest
from naming import unnamed_elements

from formation_mj import spec
from formation_mj.cli import main
from formation_mj.registry import PAPERS

NAMES = spec.builtin_names()
# Seed 004's law is continuous-time and stiff at start-up (microsecond steps for the first
# millisecond, about 1000 right-hand sides per arm): its reduced runs are two control periods of
# 1 ms, one estimator step each; the pipeline they run is the one of the shipped 10 ms period.
SHORT = {"taskspace": 0.002, "pausego": 55.0}  # seed 003: one iteration of 55 s
SHORT_SET = {"taskspace": ("run.control_period=0.001", "run.record_period=0.001")}
# Seed 004's topologies (b), (c) and the master failure differ from (a) in the graph alone (the
# failure comes at 10 s), the baseline in its law: on MuJoCo, (a) runs the arm plant's one path.
MUJOCO_ARMS_ELSEWHERE = {
    "taskspace-baseline",  # its law (24)-(25) runs on the ideal plant; the MuJoCo path is (a)'s
    "taskspace-case-b",
    "taskspace-case-c",
    "taskspace-master-failure",
    # case (a) with one remedy each: other initial values or one gain, (a)'s path on MuJoCo
    "taskspace-case-a-true-estimates",
    "taskspace-case-a-at-rest",
    "taskspace-case-a-projected",
    "taskspace-case-a-slow-kinematics",
}


def shortened(name: str) -> tuple:
    """The scenario and the overrides of its reduced run."""
    kind = spec.load(name).law.kind
    return spec.load(name, SHORT_SET.get(kind, ())), SHORT_SET.get(kind, ())


def figures(s) -> list[str]:
    """The figure names of a scenario's paper."""
    import importlib

    module = PAPERS[s.law.kind].figures
    return list(importlib.import_module(module).FIGURES) if module else []


def reduced(s) -> float:
    """Length of a scenario's reduced end-to-end run [s]: for (b), (c) and the master failure one
    control period, which builds their graphs' laws, runs their estimators over the run's grid and
    writes every output; the arms' integration from the stiff start is (a)'s and the baseline's."""
    if s.name in MUJOCO_ARMS_ELSEWHERE - {"taskspace-baseline"}:
        return s.run.control_period
    return SHORT.get(s.law.kind, 2.0)


@pytest.mark.parametrize("name", NAMES)
def test_scene_compiles_steps_cleanly_and_names_everything(name):
    from formation_mj.runner import setup

    _, plant = setup(spec.load(name), "mujoco", 0)
    model = plant.model
    assert unnamed_elements(model) == []
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=500)
    assert not any(w.number for w in data.warning)
    assert np.isfinite(data.qpos).all()


# every scenario on every plant it offers, but the MuJoCo arm plant's one path only once
END_TO_END = [
    (name, plant)
    for name in NAMES
    for plant in spec.load(name).plants
    if not (plant == "mujoco" and name in MUJOCO_ARMS_ELSEWHERE)
]


@pytest.mark.parametrize(("name", "plant"), END_TO_END)
def test_end_to_end_reduced_length(name, plant, tmp_path, capsys):
    """Every registered scenario, shorter than any of its claims' windows: every windowed claim is
    n/a, a claim measured as null is n/a, none crashes, and the exit status is 1 exactly when a
    judged claim failed."""
    s, overrides = shortened(name)
    out = tmp_path / "run"
    length = reduced(s)
    windows = [c.after for c in s.claims if c.check.endswith("_after")]
    assert all(length < after for after in windows)  # too short to judge any window
    sets = [arg for o in overrides for arg in ("--set", o)]
    argv = ["run", name, "--plant", plant, "--duration", str(length), *sets, "--out", str(out)]
    # figures are drawn for each paper's first scenario (seed 004's, 14 arms with legends, cost
    # more than its short runs: in test_registry.py only, as every paper's are)
    first = next(n for n in NAMES if spec.load(n).law.kind == s.law.kind)
    draw = name == first and s.law.kind != "taskspace"
    code = main([*argv] if draw else [*argv, "--no-figures"])
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    claims = summary["claims"]
    assert code == (1 if any(c["passed"] is False for c in claims) else 0)
    for c in claims:
        if c["check"].endswith("_after"):
            assert c["passed"] is None and c["measured"] is None, c["id"]
        if c["measured"] is None:
            assert c["passed"] is None, c["id"]  # null only together with n/a
    assert {
        "scenario",
        "plant",
        "seed",
        "sim_time_s",
        "wall_time_s",
        "phase_s",
        "physics_steps",
        "metrics",
        "claims",
        "published",
    } <= summary.keys()
    assert summary["scenario"] == name and summary["plant"] == plant
    assert summary["sim_time_s"] == pytest.approx(length)
    if PAPERS[s.law.kind].loop(s.law, plant) is not None:
        # adaptive steps: at least one right-hand side per robot per control interval
        assert summary["physics_steps"] >= s.robots.n * (round(length / s.run.period(plant)) - 1)
    else:
        assert summary["physics_steps"] == round(length / summary["timestep_s"])
    for c in summary["claims"]:
        assert {"id", "passed", "measured", "bound", "source"} <= c.keys()
        assert c["id"] in printed
    assert [p["quantity"] for p in summary["published"]] == [p.quantity for p in s.published]
    traj = np.load(out / "trajectory.npz")
    every = round(s.run.record_period / s.run.period(plant))
    assert traj["t"].shape == (round(length / s.run.period(plant) / every),)
    if s.robots.team == "arms":
        assert traj["x"].shape == (len(traj["t"]), s.robots.n, 2)
        assert traj["q"].shape == (len(traj["t"]), s.robots.n, 3)
    elif s.robots.team == "track":
        assert traj["positions"].shape == (len(traj["t"]), s.robots.n, 2)
        assert traj["readings"].shape == (len(traj["t"]), s.robots.n, 2)
    else:
        state = "poses" if s.robots.model != "point" else "positions"
        assert traj[state].shape == (len(traj["t"]), s.robots.n, 3 if state == "poses" else 2)
    for png in figures(s):
        if draw:
            assert (out / f"{png}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        else:
            assert not (out / f"{png}.png").exists()


def test_bench_writes_a_report_with_both_plants(tmp_path, capsys):
    """A suite of two papers, each scenario on both plants (every paper's report sections and
    figures: test_registry.py; the pool: test_sweep.py)."""
    out = tmp_path / "reports"
    argv = ["bench", "--suite", "front-point", "--out", str(out), "--duration", "0.1"]
    code = main([*argv, "--workers", "1", "--no-figures"])
    report = json.loads((out / "report.json").read_text())
    assert {spec.load(g["scenario"]).law.kind for g in report["scenarios"]} == {"circle", "tvf"}
    md = (out / "report.md").read_text()
    assert "## Table 2 of seed 000" in md and "## Throughput" in md
    # every verdict marked by its scenario's fragility ensemble, the promises' table on top
    assert md.index("## Promises by plant") < md.index("## Table 2 of seed 000")
    for group in report["scenarios"]:
        k = spec.load(group["scenario"]).domain.fragility
        for run in group["runs"]:
            marks = [c["robustness"] for c in run["claims"] if c["passed"] is not None]
            assert marks and all(m["members"] == k for m in marks), group["scenario"]
    assert len(report["throughput"]) == sum(len(g["runs"]) for g in report["scenarios"])
    assert report["wall_time_s"] > 0 and report["workers"] == 1
    assert code == (0 if report["passed"] else 1)
    for group in report["scenarios"]:
        s = spec.load(group["scenario"])
        assert [r["plant"] for r in group["runs"]] == list(s.plants)
    assert not list(out.glob("*.png")) and ".png)" not in md
    assert sorted(p.name for p in out.iterdir()) == [
        ".formation-mj", "report.html", "report.json", "report.md"
    ]  # fmt: skip


def test_list_shows_each_scenario_as_validated():
    """``list`` reads the files without validating them: what it shows is what ``spec.load``
    makes of them."""
    from formation_mj import catalog, runner

    for entry in catalog.entries():
        s = spec.load(entry.name)
        assert (entry.name, entry.seed, entry.section) == (s.name, s.paper.seed, s.paper.section)
        assert (entry.plants, entry.tags) == (s.plants, s.tags)
        assert entry.seed_draws == runner.seed_draws(s)
        assert entry.study == (s.degradation.grid if s.degradation else "")


def test_a_papers_seed_draws_reach_list_and_the_run_alike(monkeypatch):
    """A law that draws from the seed says so once, in its package; both views read it there."""
    import formation_mj.papers.tvf as tvf
    from formation_mj import catalog, runner

    def lossy(law):  # as a paper with a lossy network would declare it
        return ("network",) if law.get("k_f", 0) > 0 else ()

    monkeypatch.setattr(tvf, "seed_draws", lossy, raising=False)
    (entry,) = [e for e in catalog.entries() if e.name == "tvf-quadrifolium"]
    assert entry.seed_draws == ("network",)
    assert runner.seed_draws(spec.load("tvf-quadrifolium")) == ("network",)


def test_list_and_help_import_no_numerics():
    """A fast start: ``list`` and ``--help`` import neither NumPy nor pydantic nor any plant."""
    import subprocess
    import sys

    probe = (
        "import sys, contextlib, io\n"
        "from formation_mj.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['list']); main(['--help']); main(['run', '--help'])\n"
        "heavy = {'numpy', 'pydantic', 'mujoco', 'pinocchio', 'scipy', 'matplotlib', 'rerun',\n"
        "         'dm_control'}\n"
        "print(sorted(heavy & {m.split('.')[0] for m in sys.modules}))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "[]"


def test_a_run_imports_matplotlib_to_draw_and_rerun_to_record(tmp_path):
    """Figures and recordings are sinks: a run that asks for neither imports neither, and an
    ideal run never composes a MuJoCo scene (dm_control) nor loads SciPy's solvers (numba, which
    compiles every built-in law, imports SciPy's top package alone)."""
    import subprocess
    import sys

    probe = (
        "import sys, contextlib, io\n"
        "from formation_mj.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    main(['run', 'circle-et-uniform', '--plant', 'ideal', '--duration', '0.1',\n"
        f"          '--out', {str(tmp_path / 'out')!r}, '--no-figures'])\n"
        "print(sorted({'matplotlib', 'rerun', 'dm_control', 'pinocchio'}\n"
        "             & {m.split('.')[0] for m in sys.modules}\n"
        "             | {'scipy.integrate', 'scipy.stats', 'scipy.special'} & set(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "[]"


def test_bench_skips_the_scenarios_of_a_tag(tmp_path, capsys):
    out = tmp_path / "reports"
    argv = ["bench", "--suite", "front-point", "--out", str(out), "--duration", "0.1"]
    assert main([*argv, "--workers", "1", "--no-figures", "--skip", "seed-000"]) in (0, 1)
    report = json.loads((out / "report.json").read_text())
    assert {spec.load(g["scenario"]).law.kind for g in report["scenarios"]} == {"tvf"}
    assert main([*argv, "--skip", "seed-000", "--skip", "seed-001"]) == 2
    assert "no built-in scenario" in capsys.readouterr().err


def test_bench_runs_a_scenarios_trials_and_regenerates_table_1(tmp_path, capsys):
    """pause-and-go-3 has run.trials = 5: bench runs seeds 0-4 on each plant, details seed 0,
    counts the claims of all, and Table 1 is over the five (one iteration each here)."""
    out = tmp_path / "reports"
    argv = ["bench", "--suite", "pause-and-go", "--skip", "faults", "--out", str(out),
            "--no-batch-benchmark"]  # fmt: skip
    argv += ["--duration", "55"]
    main([*argv, "--workers", "1", "--no-figures"])
    printed = capsys.readouterr().out
    assert printed.count("pause-and-go-3 on mujoco (seed ") == 5
    report = json.loads((out / "report.json").read_text())
    runs = next(g["runs"] for g in report["scenarios"] if g["scenario"] == "pause-and-go-3")
    assert sorted((r["plant"], r["seed"]) for r in runs) == [
        (p, k) for p in ("ideal", "mujoco") for k in range(5)
    ]
    md = (out / "report.md").read_text()
    assert "5 trials per plant (seeds 0 to 4)" in md
    assert "| robot 2 | mujoco | 5 |" in md and "| robot 3 | ideal | 5 |" in md
    assert "Table 2 analogue, mujoco plant, seed 0" in md
    assert (
        len(
            {
                (r["plant"], r["seed"])
                for r in report["throughput"]
                if r["scenario"] == "pause-and-go-3"
            }
        )
        == 10
    )


@pytest.mark.parametrize("name", NAMES)
def test_every_scenario_declares_a_domain_that_check_passes(name):
    """Its [domain]: declared, its keys resolve, its shipped point inside (the paper's own
    hypotheses included), each variable settable, the hypothesis check callable."""
    from formation_mj.check import domain_holds

    s = spec.load(name)
    assert s.domain is not None
    assert domain_holds(s) == []
    assert set(s.domain.claims) <= {c.id for c in s.claims}
