"""Promises under attack, on a planted law with a known failing region (the toy consensus,
tests/toy_paper): R1 started far from its place with a small gain leaves the ring too slow for
its bound. CMA-ES finds it in fewer runs than random search; a counterexample replays bit for
bit; the same seed gives the same search; bad input is one line and exit 2; every point run is
inside the domain's hypotheses; a verdict at its bound's edge is fragile, a clear one robust."""

import json
import shutil

import numpy as np
import pytest

from formation_mj import domain, falsify, fragility, runner, spec
from formation_mj.cli import main
from formation_mj.evaluate import judge


def finder(path, **kw) -> falsify.Falsifier:
    space = domain.Space(spec.load(str(path)))
    return falsify.Falsifier(space, "ideal", None, 1, population=8, **kw)


def test_cma_finds_the_planted_region_in_fewer_runs_than_random(planted):
    f = finder(planted)
    budget = 100
    runs = {"cma": [], "random": []}
    for seed in range(10):
        for optimizer in runs:
            s = f.search("agrees", optimizer, budget, seed)
            runs[optimizer].append(budget + 1 if s.found is None else s.found + 1)
    assert np.mean(runs["cma"]) < np.mean(runs["random"]), runs


def test_every_point_run_is_inside_the_hypotheses(planted):
    f = finder(planted)
    s = f.search("agrees", "random", 40, 3)
    for p in s.points:
        assert f.space.violations(np.array(p["values"])) == []
    # the hypotheses do exclude part of the box: R1 within 0.5 m of R4 at (-0.9, 1.2)
    assert f.space.violations(np.array([-0.9, 1.0, 2.0]))


def test_the_same_seed_gives_the_same_search(planted):
    a = finder(planted).search("agrees", "cma", 24, 5)
    b = finder(planted).search("agrees", "cma", 24, 5)
    c = finder(planted).search("agrees", "cma", 24, 6)
    assert [p["values"] for p in a.points] == [p["values"] for p in b.points]
    assert [p["margin"] for p in a.points] == [p["margin"] for p in b.points]
    assert [p["values"] for p in a.points] != [p["values"] for p in c.points]


def test_the_counterexample_replays_bit_for_bit(planted, tmp_path, capsys):
    out = tmp_path / "cx"
    argv = ["falsify", str(planted), "--budget", "100", "--population", "8", "--workers", "1",
            "--out", str(out), "--optimizer", "cma", "--optimizer", "random"]  # fmt: skip
    assert main(argv) == 1
    lines = capsys.readouterr().out
    assert "generation 1:" in lines and "falsified in" in lines
    record = json.loads((out / "falsify.json").read_text())
    found = next(s for s in record["searches"] if s["falsified"])
    point = found["points"][found["runs_to_falsify"] - 1]
    assert point["margin"] < 0
    replay = judge(runner.run(spec.load(str(out / "counterexample.toml")), "ideal"))
    claim = next(c for c in replay.claims if c.id == "agrees")
    assert claim.margin == point["margin"]  # the same bits: the same margin, exactly
    summary = json.loads((out / "summary.json").read_text())
    assert next(c for c in summary["claims"] if c["id"] == "agrees")["margin"] == point["margin"]
    assert (out / "search.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a resumed falsify whose journal holds half the runs writes the same falsify.json
    work = tmp_path / ".again.work"
    work.mkdir()
    for name in ("plan.json", ".formation-mj"):
        shutil.copy(out / name, work / name)
    kept = (out / "runs.jsonl").read_text().splitlines()
    (work / "runs.jsonl").write_text("\n".join(kept[: len(kept) // 2]) + "\n")
    again = tmp_path / "again"
    assert main([*argv[:-5], str(again), "--optimizer", "cma", "--optimizer", "random",
                 "--resume"]) == 1  # fmt: skip
    assert json.loads((again / "falsify.json").read_text()) == record


def test_not_falsified_within_the_budget_exits_0(planted, capsys):
    argv = ["falsify", str(planted), "--claim", "settled", "--budget", "8", "--population", "4",
            "--workers", "1"]  # fmt: skip
    assert main(argv) == 0
    assert "not falsified in 8 runs" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, says",
    [
        (["--claim", "nope"], "--claim: nope: no such claim"),
        (["--budget", "0"], "--budget"),
        (["--optimizer", "bogus"], "--optimizer"),
        (["--set", "domain.variables.2.high=0.1"], "domain.variables.2.high: empty range"),
        (["--set", "domain.variables.0.key=robots.initial_poses.9.0"], "domain.variables.0.key"),
        (["--set", "domain.variables.2.low=3.0"], "domain.variables.2: the shipped law.gain"),
        (["--set", "domain.claims=['nope']"], "domain.claims: names no claim of this file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(planted, tmp_path, capsys, args, says):
    out = tmp_path / "never"
    assert main(["falsify", str(planted), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_a_scenario_without_a_domain_is_refused(planted, tmp_path, capsys):
    bare = tmp_path / "bare.toml"
    text = planted.read_text()
    bare.write_text(text[: text.index("[domain]")])
    assert main(["falsify", str(bare)]) == 2
    assert "declares no [domain]" in capsys.readouterr().err
    assert main(["run", str(bare), "--plant", "ideal", "--fragility", "4"]) == 2


def test_a_verdict_at_its_bounds_edge_is_fragile_and_a_clear_one_robust(planted, tmp_path):
    nominal = judge(runner.run(spec.load(str(planted)), "ideal"))
    edge = next(c for c in nominal.claims if c.id == "agrees").measured
    # the bound at the nominal run's own measure: a margin of 0, which 1e-9 moves either way
    text = planted.read_text().replace("bound = 0.45", f"bound = {edge!r}")
    path = tmp_path / "edge.toml"
    path.write_text(text)
    s = spec.load(str(path))
    outcome = judge(runner.run(s, "ideal"))
    rows = fragility.ensemble(domain.Space(s), "ideal", 8)
    marked = {c.id: c for c in fragility.judged(outcome, rows).claims}
    assert marked["agrees"].passed is True and marked["agrees"].margin == 0.0
    assert marked["agrees"].robustness["mark"].startswith("fragile ")
    assert 0 < marked["agrees"].robustness["disagree"] < 8
    assert marked["settled"].robustness == {**marked["settled"].robustness, "mark": "robust"}
    assert fragility.label(marked["settled"]) == "robust (8)"


def test_run_fragility_prints_and_writes_the_marks(planted, tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["run", str(planted), "--plant", "ideal", "--fragility", "4", "--out", str(out),
            "--no-figures"]  # fmt: skip
    assert main(argv) == 0
    table = capsys.readouterr().out
    assert "robustness" in table and "robust (4)" in table
    claims = json.loads((out / "summary.json").read_text())["claims"]
    assert all(c["robustness"]["members"] == 4 for c in claims)


def test_a_random_team_placed_at_its_own_draw_runs_the_same_bits():
    s = spec.load("circle-et-uniform")
    space = domain.Space(s)
    assert space.violations(space.shipped) == []
    a = runner.run(s, "ideal", duration=1.0)
    b = runner.run(space.load(space.shipped), "ideal", duration=1.0)
    assert b.spec.robots.random is None and b.spec.robots.initial_poses is not None
    for name, column in a.recording.columns.items():
        assert np.array_equal(column, b.recording.columns[name], equal_nan=True), name


def test_perturbed_members_move_by_a_relative_1e_9_within_the_ranges(planted):
    space = domain.Space(spec.load(str(planted)))
    members = space.perturbed(np.random.default_rng(0), 16)
    for x in members:
        rel = np.abs(x - space.shipped) / np.abs(space.shipped)
        assert (rel <= 1e-9).all() and (rel > 0).any()
        assert ((space.low <= x) & (x <= space.high)).all()


def test_the_attack_suite_searches_each_promise_with_both_optimisers(planted, tmp_path):
    from formation_mj import attack

    text = planted.read_text().replace("min_separation = 0.5", "min_separation = 0.5\n"
                           "attack = { budget = 40, population = 8 }")  # fmt: skip
    path = tmp_path / "attacked.toml"
    path.write_text(text)
    s = spec.load(str(path))
    out = tmp_path / "report"
    out.mkdir()
    (record,) = attack.run([s], None, 1, out, figures=True, progress=lambda line: None)
    assert record["claim"] == "agrees" and set(record["searches"]) == {"cma", "random"}
    for entry in record["searches"].values():
        assert entry["runs"] <= 40
        if entry["falsified"]:  # its counterexample replays (attack.run checked the margin)
            assert (out / entry["counterexample"]).is_file()
    lines = "\n".join(attack.section([record], {s.name: s}))
    assert "## Promises under attack" in lines and "| planted | ideal | `agrees` |" in lines
    assert (out / "planted-ideal-search.png").is_file()
    assert json.loads((out / "attack.json").read_text())[0]["claim"] == "agrees"
