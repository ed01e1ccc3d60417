"""Shared fixtures: a scenario file in a temp folder that tests can break one key at a time."""

import tomllib
from pathlib import Path

import pytest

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
