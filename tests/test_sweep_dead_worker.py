"""A worker process that dies (here: kill -9 of itself) does not hang a pooled sweep: its item is
retried once in a fresh worker, an item that kills its worker again is an error row (or
``on_death``'s result), and the other items go on."""

import json
import os
import time

import dying
import pytest

import formation_mj.sweep as sweep_mod
from formation_mj.cli import main
from formation_mj.errors import FormationError
from formation_mj.sweep import parallel


@pytest.fixture(autouse=True)
def _parent(monkeypatch):
    monkeypatch.setenv("DYING_PARENT", str(os.getpid()))


def test_an_item_that_kills_its_worker_twice_is_on_death_and_the_others_go_on(tmp_path):
    names = ["a", "always", "b", "once", "c", "d"]
    items = [(n, str(tmp_path / "once") if n == "once" else None) for n in names]
    start = time.monotonic()
    out = list(parallel(dying.item, items, 2, on_death=lambda item, why: ("died", item[0], why)))
    assert time.monotonic() - start < 30
    assert [o if isinstance(o, str) else o[:2] for o in out] == [
        "a",
        ("died", "always"),
        "b",
        "once",  # died once, then done on its retry
        "c",
        "d",
    ]
    why = out[1][2]
    assert "worker process died" in why and "signal 9, SIGKILL" in why and "retry" in why
    assert (tmp_path / "once").exists()


def test_without_on_death_a_twice_dead_worker_raises_and_errors_of_fn_go_up(tmp_path):
    items = [("a", None), ("always", None), ("b", None)]
    with pytest.raises(FormationError, match=r"'always'.*worker process died.*signal 9"):
        list(parallel(dying.item, items, 2, ordered=False))
    with pytest.raises(ValueError, match="raised in a worker"):
        list(parallel(dying.item, [("a", None), ("raise", None), ("b", None)], 2))


def test_a_sweep_whose_run_kills_its_worker_has_an_error_row_and_exits_1(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_mod, "_chunk", dying.chunk)
    monkeypatch.setenv("DYING_SEED", "1")
    out = tmp_path / "mc"
    args = ["sweep", "circle-et-uniform", "--plant", "ideal", "--seeds", "3", "--duration", "1"]
    # three workers: one job an item (a batch dies whole: the rows of its runs are its error)
    assert main([*args, "--workers", "3", "--out", str(out)]) == 1
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    assert [r["seed"] for r in runs] == [0, 1, 2]
    assert runs[0]["error"] is None and runs[2]["error"] is None and runs[0]["claims"]
    dead = runs[1]
    assert "worker process died" in dead["error"] and "signal 9" in dead["error"]
    assert (dead["claims"], dead["metrics"], dead["job"]) == ([], {}, 1)


def test_on_ray_a_task_that_kills_its_worker_twice_is_on_death(tmp_path, monkeypatch):
    from pathlib import Path

    from formation_mj.sweep import RayRunner

    here = str(Path(dying.__file__).parent)  # Ray's workers import dying too
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([here, os.environ.get("PYTHONPATH", "")]))
    items = [("a", None), ("always", None), ("once", str(tmp_path / "once")), ("b", None)]
    with RayRunner(2) as ray_runner:
        start = time.monotonic()
        out = list(ray_runner.map(dying.item, items, on_death=lambda item, why: ("died", why)))
        assert time.monotonic() - start < 30
        assert [o if isinstance(o, str) else o[0] for o in out] == ["a", "died", "once", "b"]
        assert "worker process died" in out[1][1] and "WorkerCrashedError" in out[1][1]
        with pytest.raises(FormationError, match="a Ray task failed"):  # without on_death
            list(ray_runner.map(dying.item, items[1:2]))
