"""Scenario files: the built-in ones load; every kind of bad input is one line, exit 2, no output."""

import copy
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError

from formation_mj import spec
from formation_mj.cli import main
from formation_mj.errors import ScenarioError


def test_every_builtin_scenario_loads_and_names_its_paper():
    names = spec.builtin_names()
    assert "tvf-quadrifolium" in names
    for name in names:
        s = spec.load(name)
        assert s.name == name
        assert s.paper.seed and s.paper.section and s.paper.citation


def test_written_copy_round_trips(tvf_raw, write_scenario):
    path = write_scenario(tvf_raw)
    assert spec.load(str(path)).model_dump() == spec.load("tvf-quadrifolium").model_dump()


def test_spec_is_frozen():
    s = spec.load("tvf-quadrifolium")
    with pytest.raises(ValidationError, match="frozen"):
        s.law.k_f = 1.0


def test_override_goes_through_validation():
    s = spec.load("tvf-quadrifolium", ["law.k_f=1.5", "robots.initial_poses.0.1=0.4"])
    assert s.law.k_f == 1.5
    assert s.robots.initial_poses[0][1] == 0.4


def _break(raw, path, value):
    node = raw
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return raw


BAD_FILES = [
    (("law", "bogus"), 1.0, "law.bogus", "unknown key"),
    (("tittle",), "x", "tittle", "unknown key"),
    (("law", "k_f"), "fast", "law.k_f", "number"),
    (("law", "d"), 0.0, "law.d", "greater than 0"),
    (("law", "d"), -0.3, "law.d", "greater than 0"),
    (("law", "d"), 0.6, "law.d", "Remark 1"),
    (("law", "k_m"), float("nan"), "law.k_m", "finite"),
    (("law", "leader"), 9, "law.leader", "does not exist"),
    (("law", "mu_amplitude"), 1.5, "law.mu_amplitude", "less than 1"),
    (("robots", "initial_poses"), [[0.0, 0.0]], "robots.initial_poses.0.2", "missing"),
    # offsets and leader written for five robots, four given
    (
        ("robots", "initial_poses"),
        [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]],
        "law.leader",
        "does not exist",
    ),
    (("law", "edges", 0, "to"), 6, "law.edges.0.to", "does not exist"),
    (("robots", "model"), "tank", "robots.model", "no MJCF file"),
    (("run", "duration"), KeyError, "run.duration", "missing"),
    (("run", "record_period"), 0.013, "run.control_period", "whole multiple"),
    (("claims", 0, "after"), 500.0, "claims.0.after", "before the end"),
]


@pytest.mark.parametrize(("path", "value", "key", "words"), BAD_FILES)
def test_bad_file_names_file_and_key(tvf_raw, write_scenario, path, value, key, words):
    file = write_scenario(_break(copy.deepcopy(tvf_raw), path, value))
    with pytest.raises(ScenarioError) as err:
        spec.load(str(file))
    assert err.value.source == str(file)
    assert err.value.key == key
    assert words in err.value.message


def test_graph_without_spanning_tree(tvf_raw, write_scenario):
    raw = copy.deepcopy(tvf_raw)
    raw["law"]["edges"] = [e for e in raw["law"]["edges"] if e["from"] != 5]
    with pytest.raises(ScenarioError, match="no spanning tree") as err:
        spec.load(str(write_scenario(raw)))
    assert err.value.key == "law.edges"


def test_contradictory_offsets(tvf_raw, write_scenario):
    raw = copy.deepcopy(tvf_raw)
    raw["law"]["edges"][1]["c"] = [0.0, -0.7]  # c_21 != -c_12
    with pytest.raises(ScenarioError, match="contradict") as err:
        spec.load(str(write_scenario(raw)))
    assert err.value.key == "law.edges"


def test_control_period_not_a_multiple_of_the_timestep(tvf_raw, write_scenario):
    from formation_mj.runner import run

    raw = copy.deepcopy(tvf_raw)
    raw["run"]["control_period"] = 0.005  # 2.5 MJCF steps of 2 ms
    s = spec.load(str(write_scenario(raw)))
    with pytest.raises(ScenarioError, match="whole multiple of the MJCF timestep") as err:
        run(s, "mujoco", duration=0.1)
    assert err.value.key == "run.control_period"


def test_bad_override_names_the_override():
    with pytest.raises(ScenarioError) as err:
        spec.load("tvf-quadrifolium", ["law.k_f=-2"])
    assert "(--set law.k_f=-2)" in err.value.source and err.value.key == "law.k_f"
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        spec.load("tvf-quadrifolium", ["law.k_f"])


def test_not_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        spec.load(str(bad))


def test_cli_bad_file_in_a_real_process(tvf_raw, write_scenario, tmp_path):
    raw = copy.deepcopy(tvf_raw)
    raw["law"]["k_m"] = -2.0
    file = write_scenario(raw)
    proc = subprocess.run(
        [sys.executable, "-m", "formation_mj.cli", "run", str(file), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"formation-mj: {file}: law.k_m: Input should be greater than 0"
    ]
    assert not (tmp_path / "o").exists()


def test_out_never_replaces_a_folder_that_is_not_ours(tmp_path, capsys):
    precious = tmp_path / "thesis"
    precious.mkdir()
    (precious / "chapter1.tex").write_text("years of work")
    args = ["run", "tvf-quadrifolium", "--plant", "ideal", "--duration", "0.1", "--no-figures"]
    assert main([*args, "--out", str(precious)]) == 2
    assert "is not a formation-mj output" in capsys.readouterr().err
    assert (precious / "chapter1.tex").read_text() == "years of work"
    ours = tmp_path / "run"
    assert main([*args, "--out", str(ours)]) == 0
    assert main([*args, "--out", str(ours)]) == 0  # an earlier run of ours is replaced
    assert (ours / "summary.json").is_file()
    # a file dropped into our output makes it not ours alone: refused, and the file survives
    (ours / "notes.txt").write_text("mine")
    assert main([*args, "--out", str(ours)]) == 2
    assert "'notes.txt', which formation-mj did not write" in capsys.readouterr().err
    assert (ours / "notes.txt").read_text() == "mine"
    # a symlinked --out: the folder it points to is written (and replaced), the link stays
    target, link = tmp_path / "elsewhere", tmp_path / "link"
    target.mkdir()
    link.symlink_to(target)
    for _ in range(2):
        assert main([*args, "--out", str(link)]) == 0
        assert link.is_symlink() and (target / "summary.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere", "link", "run", "thesis"]


def test_usage_errors_are_one_line(capsys):
    assert main(["run"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_jitter_that_breaks_assumption_2_is_refused():
    from formation_mj.geometry import min_front_point_gap
    from formation_mj.runner import seed_streams, setup

    s = spec.load("tvf-quadrifolium", ["robots.jitter=0.3"])
    refused = 0
    for seed in range(8):  # seed 5 breaks Assumption 2, the others keep it
        poses = np.array(s.robots.initial_poses) + seed_streams(seed)["initial_poses"].normal(
            0.0, 0.3, (5, 3)
        )
        if min_front_point_gap(poses, s.law.front_point) < s.law.d:
            refused += 1
            with pytest.raises(ScenarioError, match="Assumption 2") as err:
                setup(s, "ideal", seed)
            assert err.value.key == "robots.jitter"
        else:
            setup(s, "ideal", seed)
    assert refused > 0


def test_an_interrupted_write_leaves_the_old_output_whole(tmp_path, monkeypatch, capsys):
    from formation_mj import outputs

    args = ["run", "tvf-quadrifolium", "--plant", "ideal", "--duration", "0.1", "--no-figures"]
    out = tmp_path / "run"
    assert main([*args, "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    write = outputs.write_run

    def interrupted(outcome, folder, figures=True):
        write(outcome, folder, figures)
        raise KeyboardInterrupt  # Ctrl-C with the new files half in place

    monkeypatch.setattr(outputs, "write_run", interrupted)
    capsys.readouterr()
    assert main([*args, "--seed", "1", "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "formation-mj: interrupted"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left
