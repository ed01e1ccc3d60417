"""Monte Carlo: the same rows whatever the number of workers; pass rates and worst cases."""

import json

import pytest

from formation_mj.cli import main
from formation_mj.errors import ScenarioError
from formation_mj.sweep import grid_points, summarize, sweep


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_rows_do_not_depend_on_the_workers():
    kwargs = {"duration": 1.0, "grid": ["law.sigma=0.3,0.6"]}
    one = sweep("circle-et-uniform", "ideal", [0, 1], 1, **kwargs)
    two = sweep("circle-et-uniform", "ideal", [0, 1], 2, **kwargs)
    assert [r["seed"] for r in one] == [0, 1, 0, 1]
    assert [r["overrides"] for r in one] == [["law.sigma=0.3"]] * 2 + [["law.sigma=0.6"]] * 2
    assert json.dumps(_strip(one)) == json.dumps(_strip(two))


def test_summary_counts_passes_and_names_the_worst_seed():
    def row(seed, margin):
        passed = margin >= 0
        return {
            "seed": seed,
            "overrides": [],
            "claims": [
                {
                    "id": "c",
                    "passed": passed,
                    "margin": margin,
                    "measured": 1 - margin,
                    "bound": 1.0,
                }
            ],
        }

    (line,) = summarize([row(0, 0.5), row(1, -0.2), row(2, 0.1)])
    assert (line["passed"], line["runs"], line["worst_seed"]) == (2, 3, 1)
    assert line["worst_margin"] == pytest.approx(-0.2)


def test_grid_points_and_bad_grids():
    assert grid_points([]) == [()]
    assert grid_points(["a=1,2", "b=x"]) == [("a=1", "b=x"), ("a=2", "b=x")]
    with pytest.raises(ScenarioError):
        grid_points(["a"])
    with pytest.raises(ScenarioError, match=r"law\.sigma"):
        sweep("circle-et-uniform", "ideal", [0], 1, grid=["law.sigma=0.5,2.0"])


def test_cli_sweep_writes_its_files(tmp_path, capsys):
    out = tmp_path / "mc"
    args = ["sweep", "circle-st-uniform", "--seeds", "2", "--workers", "1", "--duration", "1"]
    assert main([*args, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "order-preserved" in printed and "2/2" in printed
    record = json.loads((out / "sweep.json").read_text())
    assert record["seeds"] == [0, 1] and len(record["runs"]) == 2
    assert (out / "sweep.md").read_text().startswith("# Sweep of circle-st-uniform")


def test_a_failing_run_is_a_row_with_its_seed_and_the_sweep_goes_on():
    """A run that diverges (k_r far beyond the sampled loop's stability) is recorded, not fatal."""
    rows = sweep("circle-et-uniform", "ideal", [0, 1], 2, grid=["law.k_r=0.002,1000"], duration=0.5)
    ok, bad = rows[:2], rows[2:]
    assert all(r["error"] is None and r["claims"] for r in ok)
    assert [r["seed"] for r in bad] == [0, 1]
    assert all("diverged" in r["error"] and r["claims"] == [] for r in bad)
    by_point = {tuple(r["overrides"]): r for r in summarize(rows)}
    failed = by_point[("law.k_r=1000",)]
    assert (failed["errors"], failed["first_error_seed"], failed["runs"]) == (2, 0, 0)
    assert by_point[("law.k_r=0.002",)]["errors"] == 0


SWEEP = ["sweep", "circle-st-uniform", "--plant", "ideal", "--seeds", "4", "--duration", "0.5"]


def test_an_interrupted_sweep_resumes_to_the_same_sweep_json(tmp_path, monkeypatch, capsys):
    import formation_mj.sweep as sweep_mod

    assert main([*SWEEP, "--workers", "2", "--out", str(tmp_path / "whole")]) == 0
    add, ran = sweep_mod.Journal.add, []

    def add_then_interrupt(self, row):
        add(self, row)
        if len(self.rows) == 2:
            raise KeyboardInterrupt

    def counted(job, result):  # every row, of a batch or of a run alone
        ran.append(job.index)
        return row(job, result)

    row = sweep_mod._row
    monkeypatch.setattr(sweep_mod.Journal, "add", add_then_interrupt)
    out = tmp_path / "cut"
    capsys.readouterr()
    assert main([*SWEEP, "--workers", "1", "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 of 4 runs kept" in err[0] and "--resume" in err[0]
    assert not out.exists() and (tmp_path / ".cut.work" / "runs.jsonl").is_file()
    # a fresh sweep may not throw the kept runs away; another plan may not resume them
    assert main([*SWEEP, "--workers", "1", "--out", str(out)]) == 2
    assert main([*SWEEP, "--workers", "1", "--out", str(out), "--resume", "--seed-start", "1"]) == 2
    monkeypatch.setattr(sweep_mod.Journal, "add", add)
    monkeypatch.setattr(sweep_mod, "_row", counted)
    assert main([*SWEEP, "--workers", "1", "--out", str(out), "--resume"]) == 0
    assert ran == [2, 3]  # only the runs not kept
    assert (out / "sweep.json").read_bytes() == (tmp_path / "whole" / "sweep.json").read_bytes()
    assert not (tmp_path / ".cut.work").exists()


def test_ctrl_c_stops_the_workers_keeps_the_finished_runs_and_exits_130(tmp_path):
    """A real SIGINT to the process group, as a terminal sends it, during a pooled sweep."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "mc"
    # 400 runs of 20 s simulated (about half a second of wall each): minutes of work, far from done
    # when the first row is on disk, however busy the machine
    args = [*SWEEP[:5], "400", "--duration", "20", "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "formation_mj.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        # as from a terminal: a shell's background job (CI's, say) would pass Ctrl-C on ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    journal = tmp_path / ".mc.work" / "runs.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (journal.exists() and journal.read_text()):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    kept = len(journal.read_text().splitlines())
    assert f"{kept} of 400 runs kept" in err
    left = deadline = time.monotonic() + 10  # no worker left behind in the group
    while left and time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
            time.sleep(0.1)
        except ProcessLookupError:
            left = None
    assert left is None, "processes of the sweep outlived it"


def test_bad_sweep_flags_and_seeds_that_draw_nothing(tmp_path, capsys):
    bad_flags = (["--workers", "-1"], ["--workers", "0"], ["--seeds", "0"], ["--resume"])
    for bad in (*bad_flags, ["--ray-address", ""]):
        assert main([*SWEEP, *bad]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    # tvf-quadrifolium has fixed poses and no noise: seeds would be copies of one run
    assert main(["sweep", "tvf-quadrifolium", "--seeds", "3"]) == 2
    assert "draws nothing from its seed" in capsys.readouterr().err
    assert (
        main(["run", "tvf-quadrifolium", "--plant", "ideal", "--duration", "0.01", "--seed", "3"])
        == 0
    )
    assert "changes nothing" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_null_margins_are_the_worst_and_print_as_n_a():
    """inf and NaN margins become null in the journal; a resumed sweep summarises those rows."""
    from formation_mj.cli import sweep_table

    def row(seed, margin):
        claim = {"id": "c", "passed": False, "margin": margin, "measured": None, "bound": 1.0}
        return {"seed": seed, "overrides": [], "error": None, "claims": [claim]}

    (line,) = summarize([row(0, -0.5), row(1, None)])
    assert (line["worst_seed"], line["worst_margin"]) == (1, None)
    assert "n/a" in sweep_table([line])


def test_a_journal_line_cut_by_a_hard_kill_is_dropped_and_its_run_redone(tmp_path):
    from formation_mj.sweep import JOURNAL, PLAN, Journal

    folder, plan = tmp_path / ".s.work", {"seeds": [0, 1]}
    Journal(folder, plan, resume=False).close()
    (folder / JOURNAL).write_text('{"job": 0, "seed": 0}\n{"job": 1, "se')
    journal = Journal(folder, plan, resume=True)
    assert list(journal.rows) == [0]
    journal.add({"job": 1, "seed": 1})
    journal.close()
    assert list(Journal(folder, plan, resume=True).rows) == [0, 1]
    assert json.loads((folder / PLAN).read_text()) == plan


# --------------------------------------------------------------------------- batches, chunks

TOY_SWEEP = {
    "overrides": ("robots.jitter=0.05",),
    "grid": ["law.gain=1,1000000"],
    "duration": 1.0,
}


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy paper registered here, its jittered scenario over two gains, the larger diverging,
    and chunks of at most two jobs; ``use(batched)`` runs it over a run axis or one run at a
    time."""
    import dataclasses
    import importlib
    from types import SimpleNamespace

    from test_registry import TOY

    import formation_mj.sweep as sweep_mod
    from formation_mj.registry import PAPERS

    kind = importlib.import_module("toy_paper.kind").KIND
    path = tmp_path / "toy-consensus.toml"
    path.write_text(TOY)
    monkeypatch.setattr(sweep_mod, "CHUNK", 2)

    def use(batched):
        monkeypatch.setitem(PAPERS._kinds, kind.name, dataclasses.replace(kind, batched=batched))

    def rows(workers):
        return sweep(str(path), "ideal", [0, 1, 2], workers, **TOY_SWEEP)

    use(True)
    return SimpleNamespace(use=use, rows=rows, path=str(path))


def test_batched_rows_are_the_rows_of_runs_one_by_one(toy, monkeypatch):
    import importlib

    import formation_mj.sweep as sweep_mod

    toy.use(False)
    alone = toy.rows(1)
    toy.use(True)
    one = toy.rows(1)
    # a spawned worker's registry lacks the toy paper: its chunk function registers it first
    worker = importlib.import_module("toy_paper.sweep_worker")
    monkeypatch.setattr(sweep_mod, "_chunk", worker.chunk)
    two = toy.rows(2)
    assert len({json.dumps(r["metrics"]) for r in alone[:3]}) == 3  # the seeds draw
    assert json.dumps(_strip(one)) == json.dumps(_strip(alone)) == json.dumps(_strip(two))
    assert [r["error"] is None for r in alone] == [True] * 3 + [False] * 3
    assert all("diverged" in r["error"] for r in alone[3:])  # a row each, in its batch too
    assert all(r["wall_time_s"] > 0 for r in one[:3])


def test_a_batch_that_fails_falls_back_to_runs_one_by_one(toy, monkeypatch):
    import importlib

    toy.use(False)
    alone = toy.rows(1)
    toy.use(True)
    law = importlib.import_module("toy_paper.law").Consensus
    stack = law.stack

    def one_only(laws):  # a batch of many cannot be joined; a run alone can
        if len(laws) > 1:
            raise RuntimeError("no batch today")
        return stack(laws)

    monkeypatch.setattr(law, "stack", one_only)
    assert json.dumps(_strip(toy.rows(1))) == json.dumps(_strip(alone))


def test_chunks_are_consecutive_jobs_to_do_and_feed_every_worker(toy):
    from formation_mj.sweep import chunks, plan

    jobs, _ = plan(toy.path, "ideal", [0, 1, 2], **TOY_SWEEP)
    todo = [j for j in jobs if j.index not in (1, 2)]  # a resumed sweep
    assert [[j.index for j in c] for c in chunks(todo)] == [[0, 3], [4, 5]]
    assert [[j.index for j in c] for c in chunks(todo, workers=4)] == [[0], [3], [4], [5]]
    mujoco, _ = plan(toy.path, "mujoco", [0, 1, 2], **TOY_SWEEP)
    assert [len(c) for c in chunks(mujoco)] == [2] * 3  # MuJoCo runs batch too
    toy.use(False)  # not batched: a job a chunk
    assert [[j.index for j in c] for c in chunks(todo)] == [[0], [3], [4], [5]]


def test_the_sweep_progress_line_counts_runs_rate_and_time_left(capsys, monkeypatch):
    from formation_mj import cli

    progress = cli.SweepProgress("sweep x [ideal]")
    progress.enabled = True
    progress(10, 50)  # resumed: 10 kept, not counted in the rate
    progress.start -= 10.0
    progress(30, 50)
    progress(50, 50)
    err = capsys.readouterr().err
    lines = err.split("\r")[1:]
    assert lines[0].startswith("sweep x [ideal] 30/50 runs, 2 runs/s, 10 s left")
    assert lines[1].startswith("sweep x [ideal] 50/50 runs, 4 runs/s, 0 s left")
    assert err.endswith("\n") and err.count("\n") == 1
