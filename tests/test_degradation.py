"""Degradation studies: a scenario's ``[degradation]`` table is a sweep that bench runs and reports,
the same rows (to the bit) as the ``formation-mj sweep`` command its report names; a bad table is
refused before anything runs."""

import json
import shlex

import pytest

from formation_mj import spec
from formation_mj.cli import main

LENGTH = "0.3"  # seconds: the law's first 30 samples, enough to send, lose and delay messages

# A built-in suite of two scenarios on seed 000's circle: the study (loss 0 and 0.5, two seeds,
# with a claim no run keeps: robots 100 km apart) and a plain scenario whose judged claims pass.
STUDY = """extends = "{base}"
name = "toy-loss"
title = "The circle losing messages"
tags = ["toy"]
plants = ["ideal"]

[degradation]
key = "faults.loss"
values = [0.0, 0.5]
plant = "ideal"
seeds = 2

[[claims]]
id = "far-apart"
signal = "min_pair_distance"
check = "min_at_least"
bound = 1e5
source = "none: a claim made to fail"

[[claims]]
id = "radius-late"
signal = "radius_error"
check = "below_after"
bound = 1.0
after = 100.0
source = "judged after 100 s: never in a run of 0.3 s"

{kept}"""
KEPT = """
[[claims]]
id = "no-collision"
signal = "min_pair_distance"
check = "min_above"
bound = 0.5
source = "Definition 5"
"""
PLAIN = """extends = "{base}"
name = "toy-plain"
tags = ["toy"]
plants = ["ideal"]
{kept}"""


@pytest.fixture
def toys(tmp_path, builtins):
    """The two scenarios as the built-in ones."""
    texts = {"toy-loss": STUDY, "toy-plain": PLAIN}
    builtins({k: t.replace("{kept}", KEPT) for k, t in texts.items()}, "circle-et-uniform")
    return tmp_path


def test_bench_runs_a_study_as_the_sweep_its_report_names(toys, capsys):
    """The study's four runs (2 points x 2 seeds) in the report, curve and break points, and its
    failing claim does not fail the suite; the named sweep command writes the same sweep.json."""
    out = toys / "bench"
    argv = ["bench", "--suite", "toy", "--duration", LENGTH, "--workers", "1", "--out", str(out)]
    assert main(argv) == 0  # toy-plain's claims pass; the study measures
    report = json.loads((out / "report.json").read_text())
    assert [g["scenario"] for g in report["scenarios"]] == ["toy-plain"]  # the study is no run
    (study,) = report["degradation"]
    assert (study["scenario"], study["key"], study["runs"], study["seeds"]) == (
        "toy-loss", "faults.loss", 4, 2
    )  # fmt: skip
    far = study["curves"]["far-apart"]
    assert far["x"] == [0.0, 0.5] and far["pass_rate"] == [0.0, 0.0]
    assert study["break_points"]["far-apart"] == {"first_failing": 0.0, "most_failing": 0.0}
    assert study["curves"]["no-collision"]["pass_rate"] == [1.0, 1.0]
    assert study["break_points"]["no-collision"] == {"first_failing": None, "most_failing": None}
    md = (out / "report.md").read_text()
    assert "## Degradation study `toy-loss`" in md and f"`{study['command']}`" in md
    assert "![degradation](toy-loss-degradation.png)" in md
    assert (out / "toy-loss-degradation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| 0.5 | 0 [0.00, 0.84] (" in md  # far-apart's row at loss 0.5: pass rate 0 of 2

    command = shlex.split(study["command"])
    assert command[:3] == ["formation-mj", "sweep", "toy-loss"] and "--duration" in command
    capsys.readouterr()
    swept = toys / "sweep"
    assert main([*command[1:], "--workers", "1", "--out", str(swept)]) == 1  # far-apart fails
    assert (swept / "sweep.json").read_bytes() == (out / "toy-loss-sweep.json").read_bytes()


def _refuse(constant: str):
    raise AssertionError(f"{constant} is not JSON")


def test_a_suite_of_studies_alone_writes_its_report(toys):
    """Strict JSON: a claim no run judged has null curves."""
    out = toys / "bench"
    argv = ["bench", "--suite", "toy", "--duration", LENGTH, "--workers", "1", "--no-figures"]
    (toys / "scenarios" / "toy-plain.toml").unlink()
    assert main([*argv, "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["scenarios"] == [] and len(report["degradation"]) == 1
    strict = json.loads((out / "report.json").read_text(), parse_constant=_refuse)
    late = strict["degradation"][0]["curves"]["radius-late"]
    assert late["pass_rate"] == [None, None] and late["errors"] == [0, 0]
    assert strict["degradation"][0]["break_points"]["radius-late"] == {
        "first_failing": None, "most_failing": None
    }  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == [
        ".formation-mj", "report.html", "report.json", "report.md", "toy-loss-sweep.json"
    ]  # fmt: skip


BAD = [
    ('key = "faults.loss"', 'key = "faults.los"', "degradation.key"),
    ("values = [0.0, 0.5]", "values = [0.0, 1.5]", "degradation.values"),
    ("values = [0.0, 0.5]", "values = [0.5, 0.0]", "degradation.values"),
    ("values = [0.0, 0.5]", "values = [0.5]", "degradation.values"),
    ("values = [0.0, 0.5]", 'values = ["none", "half"]', "degradation.values"),
    ('plant = "ideal"', 'plant = "mujoco"', "degradation.plant"),
    ("seeds = 2", "seeds = 0", "degradation.seeds"),
    ('key = "faults.loss"', 'key = "run.trials"', "degradation.key"),
    ('key = "faults.loss"', 'key = "law.desired_angles.9"', "degradation.key"),
    ('key = "faults.loss"', 'key = "law.sigma"', "degradation.values"),  # sigma 0 is refused
    ("seeds = 2", "seeds = 2\nworkers = 4", "degradation.workers"),
]


@pytest.mark.parametrize(("old", "new", "key"), BAD)
def test_a_bad_study_is_refused_by_run_and_bench_alike(toys, old, new, key, capsys):
    path = toys / "scenarios" / "toy-loss.toml"
    path.write_text(path.read_text().replace(old, new))
    for argv in (
        ["run", "toy-loss", "--plant", "ideal", "--duration", LENGTH, "--no-figures"],
        ["bench", "--suite", "toy", "--duration", LENGTH, "--out", str(toys / "bench")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{path}: {key}" in err[0], err
    assert not (toys / "bench").exists()


def test_every_shipped_study_sweeps_its_fault_from_zero():
    """The shipped studies: loss 0 to 0.5 and delay 0 to 20 samples over 20 seeds (the
    issue's degradation sweep), each starting at the fault-free scenario."""
    studies = {n: spec.load(n).degradation for n in spec.builtin_names()}
    studies = {n: d for n, d in studies.items() if d is not None}
    assert {d.key for d in studies.values()} == {"faults.loss", "faults.delay"}
    for d in studies.values():
        assert d.seeds >= 20 and d.values[0] == 0
        assert d.values[-1] == {"faults.loss": 0.5, "faults.delay": 20}[d.key]


def test_a_study_whose_every_run_raised_says_so(toys, monkeypatch, capsys):
    """The curves are the errors, the report names the first, and stderr says it too."""
    from formation_mj import runner
    from formation_mj.errors import DivergenceError

    def broken(*args, **kwargs):
        raise DivergenceError("ideal plant diverged at t = 0.1 s, robot R2")

    monkeypatch.setattr(runner, "runs", broken)  # each run alone too, after its batch raised
    (toys / "scenarios" / "toy-plain.toml").unlink()
    out = toys / "bench"
    argv = ["bench", "--suite", "toy", "--duration", LENGTH, "--workers", "1", "--no-figures"]
    assert main([*argv, "--out", str(out)]) == 0  # a study measures
    assert "4 runs raised" in capsys.readouterr().err.replace("4 of 4", "4")
    (study,) = json.loads((out / "report.json").read_text())["degradation"]
    assert study["curves"]["(every run)"]["errors"] == [2, 2]
    assert study["curves"]["(every run)"]["pass_rate"] == [0.0, 0.0]
    md = (out / "report.md").read_text()
    assert "4 of 4 runs raised" in md and "robot R2" in md


def test_a_scenario_whose_first_trial_stopped_is_shown_by_its_next(builtins, tmp_path, monkeypatch):
    """run.trials = 2 and seed 0 diverges: the section details seed 1, the trials line counts the
    stopped run, and the suite fails."""
    from formation_mj import runner
    from formation_mj.errors import DivergenceError

    text = PLAIN.replace("{kept}", KEPT).replace('"toy-plain"', '"toy-trials"')
    builtins({"toy-trials": text + "\n[run]\ntrials = 2\n"}, "circle-et-uniform")
    real = runner.runs

    def seed_0_diverges(specs, plant, seeds, *args, **kwargs):  # the trials run as one batch
        results = real(specs, plant, seeds, *args, **kwargs)
        stop = DivergenceError("ideal plant diverged at t = 0.1 s, robot R2")
        return [stop if seed == 0 else r for r, seed in zip(results, seeds, strict=True)]

    monkeypatch.setattr(runner, "runs", seed_0_diverges)
    out = tmp_path / "bench"
    argv = [
        "bench",
        "--suite",
        "toy",
        "--duration",
        LENGTH,
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-fragility",
    ]  # fmt: skip (the stand-in batch gives results, not a sweep's rows)
    assert main(argv) == 1
    report = json.loads((out / "report.json").read_text())
    assert [r["seed"] for g in report["scenarios"] for r in g["runs"]] == [1]
    assert [(r["scenario"], r["seed"]) for r in report["stopped"]] == [("toy-trials", 0)]
    md = (out / "report.md").read_text()
    assert "are seed 1's" in md and "of 2 pass every claim (1 stopped)" in md
