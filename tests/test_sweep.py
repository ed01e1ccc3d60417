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


def test_a_run_that_fails_in_a_worker_is_reported_not_hung():
    """Errors raised inside pool workers travel back (they pickle) and stop the sweep."""
    import pickle

    err = ScenarioError("f.toml", "law.k", "bad")
    assert str(pickle.loads(pickle.dumps(err))) == str(err)
    with pytest.raises(ScenarioError, match="min_separation"):
        sweep(
            "circle-et-uniform",
            "ideal",
            [0, 1],
            2,
            ("robots.random.min_separation=500.0",),
            duration=0.1,
        )
