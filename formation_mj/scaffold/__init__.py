"""``formation-mj new NAME``: a small working package of a paper of one's own, found through the
entry-point group ``formation_mj.papers``. The templates beside this file are copied with
``{{name}}`` replaced by the paper's name (its package's and its ``[law]`` kind's); the law's own
modules are the built-in example law's (``registry.EXAMPLE``), its kind renamed, so that the
package starts as a law that runs on the shared tasks too."""

import importlib.resources
import re
from pathlib import Path

from formation_mj.errors import FormationError

# The files of a new package: template -> path in the package folder ({{name}} in both replaced);
# a plain name is the built-in example law's module (mobile), a team's folder holds its own.
COMMON = {
    "pyproject.toml.tmpl": "pyproject.toml",
    "init.py.tmpl": "{{name}}/__init__.py",
    "workflow.yml.tmpl": ".github/workflows/formation-mj.yml",  # its bench in CI (docs/ci.md)
}
FILES = {
    "mobile": {
        **COMMON,
        "config.py": "{{name}}/config.py",
        "law.py": "{{name}}/law.py",
        "metrics.py": "{{name}}/metrics.py",
        "kind.py": "{{name}}/kind.py",
        "hypotheses.py": "{{name}}/hypotheses.py",
        "scenario.toml.tmpl": "{{name}}/scenarios/{{name}}-consensus.toml",
        "task.toml.tmpl": "{{name}}/scenarios/{{name}}-task-circle.toml",
        "test.py.tmpl": "tests/test_{{name}}.py",
    },
    **{
        team: {
            **COMMON,
            **{
                f"{team}/{m}.py.tmpl": f"{{{{name}}}}/{m}.py"
                for m in ("config", "law", "metrics", "kind")
            },
            f"{team}/scenario.toml.tmpl": "{{name}}/scenarios/{{name}}-consensus.toml",
            f"{team}/test.py.tmpl": "tests/test_{{name}}.py",
        }
        for team in ("arms", "track")
    },
}
NAME = re.compile(r"[a-z][a-z0-9_]{0,39}")
TEAMS = tuple(FILES)  # mobile: points or wheeled robots' front points; arms: torques; track: phases


def write(name: str, folder: Path, team: str = "mobile") -> list[Path]:
    """Write the package of paper ``name`` into ``folder`` (a new folder); returns its files.

    Raises:
        FormationError: the name is not a Python package name or is a registered paper's, the
            team is not one the example law drives, or the folder exists.
    """
    from formation_mj.registry import EXAMPLE, PAPERS

    if not NAME.fullmatch(name):
        raise FormationError(
            f"new: {name!r} is not a package name (lower-case letters, digits and _, from a letter)"
        )
    if name in PAPERS:
        raise FormationError(f"new: {name!r} is a registered paper's name already")
    if team not in TEAMS:
        raise FormationError(f"new: --team {team}: one of {', '.join(TEAMS)}")
    if folder.exists():
        raise FormationError(f"new: --out {folder} exists already: name a new folder")
    here = Path(__file__).parent
    example = Path(str(importlib.resources.files(PAPERS.package(EXAMPLE))))
    written = []
    for template, target in FILES[team].items():
        path = folder / target.replace("{{name}}", name)
        path.parent.mkdir(parents=True, exist_ok=True)
        if template.endswith(".tmpl"):
            text = (here / template).read_text().replace("{{name}}", name)
        else:  # the example law's module, its kind's name the package's
            text = (example / template).read_text().replace(f'"{EXAMPLE}"', f'"{name}"')
        path.write_text(text)
        written.append(path)
    return written
