"""Papers outside the package: ``formation-mj new`` writes a working package, found through the
entry-point group ``formation_mj.papers``; a clashing or broken plugin is one line, never the
end of ``list`` or of the other papers."""

import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from formation_mj.cli import main
from formation_mj.registry import PAPERS


def test_new_writes_a_package_and_refuses_bad_names(tmp_path, capsys):
    out = tmp_path / "mylaw"
    assert main(["new", "mylaw", "--out", str(out)]) == 0
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == [
        ".github/workflows/formation-mj.yml",
        "mylaw/__init__.py", "mylaw/config.py", "mylaw/hypotheses.py", "mylaw/kind.py",
        "mylaw/law.py",
        "mylaw/metrics.py", "mylaw/scenarios/mylaw-consensus.toml",
        "mylaw/scenarios/mylaw-task-circle.toml", "pyproject.toml", "tests/test_mylaw.py",
    ]  # fmt: skip
    assert (
        '[project.entry-points."formation_mj.papers"]\nmylaw = "mylaw"'
        in (out / "pyproject.toml").read_text()
    )
    assert "{{" not in "".join((out / f).read_text() for f in files)
    capsys.readouterr()
    for argv in (["new", "Bad-Name"], ["new", "circle"], ["new", "other", "--out", str(out)]):
        assert main([*argv, "--out", str(tmp_path / "x")] if len(argv) == 2 else argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("formation-mj: new:")
    assert not (tmp_path / "x").exists()


def _dist(where: Path, project: str, entries: dict[str, str]) -> None:
    """An installed distribution's metadata on a path: its entry points in our group."""
    info = where / f"{project}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project}\nVersion: 0.1\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entries.items())
    (info / "entry_points.txt").write_text(f"[formation_mj.papers]\n{lines}")


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """The registry as it is, restored after the test; ``tmp_path`` on sys.path; no package
    ``mylaw`` of another test's imported (each test writes its own)."""
    for attr in ("_packages", "_kinds", "external", "problems"):
        monkeypatch.setattr(PAPERS, attr, dict(getattr(PAPERS, attr)))
    monkeypatch.syspath_prepend(str(tmp_path))

    def forget() -> None:
        for module in [m for m in sys.modules if m.split(".")[0] in ("mylaw", "other")]:
            del sys.modules[module]

    forget()
    yield tmp_path
    forget()


def test_a_scaffold_on_the_path_is_listed_run_and_swept(plugins, capsys):
    assert main(["new", "mylaw", "--out", str(plugins / "src")]) == 0
    (plugins / "src" / "mylaw").rename(plugins / "mylaw")  # importable from the path
    _dist(plugins, "mylaw", {"mylaw": "mylaw"})
    PAPERS.discover()
    assert PAPERS.external == {"mylaw": "mylaw"} and not PAPERS.problems
    capsys.readouterr()
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert "mylaw-consensus" in listed and "external: package mylaw" in listed
    assert "circle-et-uniform" in listed
    assert main(["run", "mylaw-consensus", "--plant", "ideal"]) == 0
    assert "agrees  PASS" in capsys.readouterr().out
    assert main(["run", "mylaw-consensus", "--plant", "ideal", "--set", "law.gain=0.2"]) == 1
    bench = ["bench", "--suite", "mylaw", "--out", str(plugins / "b"), "--no-figures"]
    assert main([*bench, "--duration", "4"]) == 0  # its tag is a suite
    assert "mylaw-consensus" in (plugins / "b" / "report.md").read_text()
    # and on the shared task, beside the papers' laws, in the comparison
    task = ["bench", "--suite", "task-circle", "--out", str(plugins / "t"), "--no-figures"]
    assert main([*task, "--duration", "1", "--no-batch-benchmark"]) in (0, 1)
    compared = (plugins / "t" / "report.md").read_text().split("## Laws on shared tasks")[1]
    for law in ("mylaw", "tvf", "observer", "consensus"):
        assert f"| {law} | `" in compared, law


def test_clashing_and_broken_plugins_are_one_line_and_break_nothing_else(plugins, capsys):
    _dist(plugins, "copycat", {"circle": "copycat"})  # a built-in's name
    _dist(plugins, "twin_a", {"twin": "twin_a"})
    _dist(plugins, "twin_b", {"twin": "twin_b"})  # two packages, one name
    broken = plugins / "broken"
    (broken / "scenarios").mkdir(parents=True)
    (broken / "__init__.py").write_text("")
    (broken / "config.py").write_text("raise RuntimeError('no config today')\n")
    (broken / "scenarios" / "broken-run.toml").write_text(
        'name = "broken-run"\n[law]\nkind = "broken"\n'
    )
    _dist(plugins, "broken", {"broken": "broken"})
    garbled = plugins / "garbled"  # a scenario file that is not TOML
    (garbled / "scenarios").mkdir(parents=True)
    (garbled / "__init__.py").write_text("")
    (garbled / "scenarios" / "garbled-run.toml").write_text("name = = 1\n")
    _dist(plugins, "garbled", {"garbled": "garbled"})
    PAPERS.discover()
    assert "circle" not in PAPERS.external and PAPERS.external["broken"] == "broken"
    assert "formation_mj's already" in PAPERS.problems["copycat"]
    assert "also claimed by twin_b" in PAPERS.problems["twin_a"]
    capsys.readouterr()
    assert main(["list"]) == 0  # every other scenario listed, each problem one line on stderr
    out, err = capsys.readouterr()
    assert "circle-et-uniform" in out and "broken-run" in out
    assert sorted(line.split()[4] for line in err.strip().splitlines()) == [
        "copycat:", "garbled:", "twin_a:", "twin_b:"
    ]  # fmt: skip
    assert "not valid TOML" in err
    assert main(["run", "broken-run", "--plant", "ideal"]) == 2  # where it was asked for
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "package broken" in line and "no config today" in line
    # the other papers run as before (a claim may fail at this length: status 1, not 2)
    assert main(["run", "circle-et-uniform", "--plant", "ideal", "--duration", "0.05"]) in (0, 1)
    assert "no-collision" in capsys.readouterr().out


def test_a_scaffold_installs_in_a_fresh_environment_and_passes_its_own_tests(tmp_path):
    """As the docs say: new, pip install -e, list, run, check, the package's tests; the
    environment sees this formation-mj through a path file (no download of it)."""
    out = tmp_path / "mylaw"
    assert main(["new", "mylaw", "--out", str(out)]) == 0
    env = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True)
    python = str(env / "bin" / "python")
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    host = sysconfig.get_paths()["purelib"]
    (Path(site) / "formation_mj_host.pth").write_text(f"import site; site.addsitedir({host!r})\n")
    pip = subprocess.run(
        [python, "-m", "pip", "install", "-q", "-e", str(out)], capture_output=True, text=True
    )
    assert pip.returncode == 0, pip.stderr[-2000:]

    elsewhere = tmp_path / "elsewhere"  # not beside the project folder: -m puts cwd on the path
    elsewhere.mkdir()

    def cli(*args):
        return subprocess.run(
            [python, "-m", "formation_mj.cli", *args], capture_output=True, text=True, cwd=elsewhere
        )

    listed = cli("list")
    assert listed.returncode == 0 and "external: package mylaw" in listed.stdout
    ran = cli("run", "mylaw-consensus", "--plant", "ideal")
    assert ran.returncode == 0 and "agrees  PASS" in ran.stdout, ran.stderr
    checked = cli("check", "mylaw")
    assert checked.returncode == 0 and "every invariant holds" in checked.stdout, checked.stderr
    own = subprocess.run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"],
                         cwd=out, capture_output=True, text=True)  # fmt: skip
    assert own.returncode == 0, own.stdout[-2000:]


@pytest.mark.parametrize(("team", "soft"), [("arms", "law.gain=0.5"), ("track", "law.gain=0.02")])
def test_new_for_arms_and_for_a_track_runs_and_keeps_every_invariant(plugins, capsys, team, soft):
    """--team arms (Jacobian-transpose consensus of the end effectors, torques) and --team track
    (midpoint consensus of sonar robots on the taped circle, phase moves): each package keeps the
    registry's invariants, its claim passes, and a gain too small fails it."""
    assert main(["new", "mylaw", "--team", team, "--out", str(plugins / "src")]) == 0
    (plugins / "src" / "mylaw").rename(plugins / "mylaw")
    _dist(plugins, "mylaw", {"mylaw": "mylaw"})
    PAPERS.discover()
    assert main(["check", "mylaw"]) == 0
    assert main(["run", "mylaw-consensus", "--plant", "ideal"]) == 0
    assert main(["run", "mylaw-consensus", "--plant", "ideal", "--set", soft]) == 1
    assert main(["new", "other", "--team", "legs", "--out", str(plugins / "x")]) == 2


def test_check_passes_a_sound_paper_and_names_each_broken_invariant(plugins, capsys):
    """The scaffold keeps every invariant; a law that imports mujoco and a metric it does not
    declare are a line each, naming the module or file, and exit 1."""
    assert main(["new", "mylaw", "--out", str(plugins / "src")]) == 0
    (plugins / "src" / "mylaw").rename(plugins / "mylaw")
    _dist(plugins, "mylaw", {"mylaw": "mylaw"})
    PAPERS.discover()
    capsys.readouterr()
    assert main(["check", "mylaw"]) == 0
    assert "2 scenario file(s): every invariant holds" in capsys.readouterr().out
    package = plugins / "mylaw"
    law = package / "law.py"
    law.write_text("import mujoco  # a law that needs the simulator\n" + law.read_text())
    metrics = package / "metrics.py"
    metrics.write_text(metrics.read_text().replace(
        'return {"disagreement_final_m"', 'return {"undeclared": 0.0, "disagreement_final_m"'))  # fmt: skip
    for module in [m for m in sys.modules if m == "mylaw" or m.startswith("mylaw.")]:
        del sys.modules[module]
    PAPERS._kinds.pop("mylaw", None)
    assert main(["check", "mylaw"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert any("mylaw.law: must import without mujoco" in line for line in err)
    assert any("metrics and their @produces differ in ['undeclared']" in line for line in err)
    assert main(["check", "no-such-paper"]) == 2
