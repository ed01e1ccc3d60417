"""Shared fixtures: a scenario file in a temp folder that tests can break one key at a time."""

import importlib
import tomllib
from pathlib import Path

import pytest

from formation_mj.registry import PAPERS
from formation_mj.spec import resolve

TVF = "tvf-quadrifolium"


def dump_toml(data: dict) -> str:
    """Minimal TOML writer for the scenario shapes used here (tables, arrays, inline tables)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v) and k != "edges":
            tables.extend((f"[{k}]", x) for x in v)
        else:
            lines.append(f"{k} = {value(v)}")
    for name, table in tables:
        lines.append(f"\n[{name}]")
        lines += [f"{k} = {value(x)}" for k, x in table.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture
def tvf_raw() -> dict:
    """The tvf-quadrifolium scenario as a plain dict."""
    return tomllib.loads(resolve(TVF).read_text())


@pytest.fixture
def write_scenario(tmp_path: Path):
    """Write a dict as a scenario file and return its path."""

    def write(data: dict, name: str = "case.toml") -> Path:
        path = tmp_path / name
        path.write_text(dump_toml(data))
        return path

    return write


@pytest.fixture
def builtins(tmp_path: Path, monkeypatch):
    """Make scenario texts the built-in ones (catalog's folder replaced): ``{base}`` in a text is
    the path of the built-in scenario ``base`` names. Returns the folder."""
    from formation_mj import catalog

    def install(texts: dict[str, str], base: str) -> Path:
        path = (catalog.scenario_dir() / f"{base}.toml").as_posix()
        folder = tmp_path / "scenarios"
        folder.mkdir()
        for name, text in texts.items():
            (folder / f"{name}.toml").write_text(text.format(base=path))
        monkeypatch.setattr(catalog, "scenario_dir", lambda: folder)
        return folder

    return install


# A toy fourth paper's scenario (tests/toy_paper), four single integrators on a ring.
TOY = """
name = "toy-consensus"
title = "Displacement consensus of four single integrators on a ring"
plants = ["ideal", "mujoco"]
[paper]
seed = "toy"
citation = "a test"
section = "all of it"
[run]
duration = 4.0
control_period = 0.01
record_period = 0.05
[robots]
model = "point"
initial_poses = [[-1.2, -0.9, 0.0], [0.8, -1.1, 0.0], [1.1, 0.9, 0.0], [-0.9, 1.2, 0.0]]
[law]
kind = "consensus"
gain = 1.0
offsets = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
edges = [
  { from = 1, to = 2 }, { from = 2, to = 1 }, { from = 2, to = 3 }, { from = 3, to = 2 },
  { from = 3, to = 4 }, { from = 4, to = 3 }, { from = 4, to = 1 }, { from = 1, to = 4 },
]
[[claims]]
id = "agrees"
signal = "disagreement"
check = "below_after"
bound = 0.01
after = 3.0
source = "consensus: the ring's lambda_2 = 2 makes the disagreement e^(-2 t)"
[[published]]
quantity = "disagreement at the end (m)"
paper = "-> 0"
metric = "disagreement_final_m"
"""


# The planted law: the toy scenario over 1 s. The disagreement after 0.9 s is about
# 0.75 |p_1(0) - c_1| e^(-1.8 k): above 0.45 only where R1 starts near the box's far corner and k
# is near its low end (about 2 % of the domain by measure, measured on 400 uniform draws).
PLANTED = """extends = "{toy}"
name = "planted"
title = "Consensus on a ring, too slow for its bound in one corner of its domain"
plants = ["ideal"]
[run]
duration = 1.0
[law]
gain = 2.0
[[claims]]
id = "agrees"
signal = "disagreement"
check = "below_after"
bound = 0.45
after = 0.9
source = "consensus: the ring's lambda_2 = 2 makes the disagreement e^(-2 k t)"
[[claims]]
id = "settled"
signal = "disagreement"
check = "below_after"
bound = 1.0
after = 0.9
source = "a clear margin"
[domain]
claims = ["agrees"]
min_separation = 0.5
[[domain.variables]]
name = "x1"
key = "robots.initial_poses.0.0"
low = -3.0
high = 1.0
source = "choice: R1's start"
[[domain.variables]]
name = "y1"
key = "robots.initial_poses.0.1"
low = -3.0
high = 1.0
source = "choice: R1's start"
[[domain.variables]]
name = "gain"
key = "law.gain"
low = 0.5
high = 4.0
distribution = "log-uniform"
source = "choice: the gain k"
"""


@pytest.fixture
def planted(tmp_path, monkeypatch):
    """The toy paper registered for this test only, and the planted scenario file."""
    kind = importlib.import_module("toy_paper.kind").KIND
    monkeypatch.setitem(PAPERS._kinds, kind.name, kind)
    toy = tmp_path / "toy-consensus.toml"
    toy.write_text(TOY)
    path = tmp_path / "planted.toml"
    path.write_text(PLANTED.replace("{toy}", toy.as_posix()))
    return path
