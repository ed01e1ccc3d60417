"""One exit status for ``run``, ``bench`` and ``sweep``, through the CLI entry point: 0 when every
claim that could be judged passed (n/a claims do not fail a run), 1 when one failed or a run
diverged, 2 on bad input, 130 when interrupted."""

import json

import pytest

from formation_mj import runner
from formation_mj.cli import main
from formation_mj.errors import DivergenceError

LENGTH = "0.1"  # seed 001's windows open at 30 s: its three whole-run claims are judged, two n/a

# A built-in suite of two scenarios, each on the ideal plant: tvf-quadrifolium as shipped, and the
# same with a claim no run can keep (two axles 100 m apart in a formation of metres).
KEPT = """extends = "{base}"
name = "exit-kept"
tags = ["exit-kept"]
plants = ["ideal"]
"""
BROKEN = """extends = "{base}"
name = "exit-broken"
tags = ["exit-broken"]
plants = ["ideal"]

[[claims]]
id = "axles-far-apart"
signal = "min_axle_distance"
check = "min_at_least"
bound = 100.0
source = "none: a claim made to fail"
"""


@pytest.fixture
def suite(tmp_path, builtins):
    """The two scenarios as the built-in ones."""
    builtins({"exit-kept": KEPT, "exit-broken": BROKEN}, "tvf-quadrifolium")
    return tmp_path


def commands(name: str, out) -> dict[str, list[str]]:
    """The three commands on one scenario (bench by its own tag), in this process."""
    return {
        "run": ["run", name, "--plant", "ideal", "--duration", LENGTH, "--no-figures"],
        "bench": ["bench", "--suite", name, "--duration", LENGTH, "--workers", "1",
                  "--no-figures", "--out", str(out / f"bench-{name}")],
        "sweep": ["sweep", name, "--seeds", "1", "--workers", "1", "--duration", LENGTH],
    }  # fmt: skip


def test_run_bench_and_sweep_agree_on_kept_and_broken_claims(suite, capsys):
    """The scenario whose judged claims pass exits 0 from all three, though two of its claims are
    n/a; the one with a failing claim exits 1 from all three."""
    for name, expected in (("exit-kept", 0), ("exit-broken", 1)):
        codes = {cmd: main(argv) for cmd, argv in commands(name, suite).items()}
        assert codes == dict.fromkeys(codes, expected), name
    report = json.loads((suite / "bench-exit-kept" / "report.json").read_text())
    claims = report["scenarios"][0]["runs"][0]["claims"]
    assert [c["passed"] for c in claims] == [None, None, True, True, True]


def test_bad_input_exits_2_from_each(suite, capsys):
    for cmd, argv in commands("exit-kept", suite).items():
        bad = [*argv, "--set", "law.no_such_gain=1"] if cmd != "bench" else [*argv, "--skip", "x"]
        assert main(bad) == 2, cmd
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and err.startswith("formation-mj: "), err


def test_a_diverging_run_exits_1_and_an_interrupted_one_130(suite, monkeypatch, capsys):
    """A divergence is a result (the law or plant broke down), not bad input; Ctrl-C is 130."""
    real = runner.run
    for raised, expected in ((DivergenceError("ideal plant diverged at t = 0.05 s, robot R1"), 1),
                             (KeyboardInterrupt(), 130)):  # fmt: skip

        def broken(*args, _raised=raised, **kwargs):
            raise _raised

        monkeypatch.setattr(runner, "run", broken)
        monkeypatch.setattr(runner, "runs", broken)  # the engine: bench and sweep run batches
        for cmd, argv in commands("exit-kept", suite).items():
            assert main(argv) == expected, (cmd, raised)
            if expected == 1 and cmd != "sweep":  # the sweep keeps the error in its row
                assert "robot R1" in capsys.readouterr().err
            if expected == 1 and cmd == "bench":  # the suite went on to its report
                report = json.loads((suite / "bench-exit-kept" / "report.json").read_text())
                assert report["passed"] is False and report["scenarios"] == []
                (row,) = report["stopped"]
                assert (row["scenario"], row["plant"]) == ("exit-kept", "ideal")
                assert "robot R1" in row["error"]
                md = (suite / "bench-exit-kept" / "report.md").read_text()
                assert "## Runs that stopped" in md and "robot R1" in md
        monkeypatch.setattr(runner, "run", real)
