"""Write a run's files: summary.json, trajectory.npz (columnar), PNG figures.

Folders are written beside their destination and moved into place when complete, so an error never
leaves a half-written output folder.
"""

import importlib
import json
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from formation_mj.errors import FormationError
from formation_mj.evaluate import summary
from formation_mj.recording import Outcome, decimation
from formation_mj.registry import PAPERS

# A folder holding one of these is one of ours, and may be replaced by a new run.
OUR_FILES = ("summary.json", "report.json")


def check_destination(out: Path, flag: str = "--out") -> Path:
    """``out`` as a folder we may create or replace, or a FormationError saying why not.

    An existing folder is replaced only if it is empty or holds a previous run or report.
    """
    out = Path(out).expanduser()
    resolved = out.resolve()
    if resolved in (Path.cwd().resolve(), Path.home().resolve(), Path(resolved.anchor)):
        raise FormationError(f"{flag} {out}: refusing to replace the current, home or root folder")
    if out.exists() and not out.is_dir():
        raise FormationError(f"{flag} {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not any((out / f).is_file() for f in OUR_FILES):
        raise FormationError(
            f"{flag} {out}: folder exists and holds no earlier formation-mj output"
        )
    return out


@contextmanager
def staged(out: Path) -> Iterator[Path]:
    """A temporary folder that replaces ``out`` when the block completes, and vanishes if it fails."""
    out = check_destination(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise FormationError(f"--out {out}: cannot write there ({exc.strerror})") from None
    tmp.chmod(0o755)  # mkdtemp makes it private; a report is for others to read
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out.exists():
        shutil.rmtree(out)
    tmp.rename(out)


def trajectory(outcome: Outcome) -> dict[str, np.ndarray]:
    """Columns of the run decimated to the scenario's record period, plus the claim signals."""
    r = outcome.result
    k = decimation(r)
    cols = {"t": r.recording.t[k]}
    cols.update({name: v[k] for name, v in r.recording.columns.items()})
    cols.update({name: v[k] for name, v in outcome.series.items()})
    return cols


def write_figures(outcomes: list[Outcome], folder: Path, prefix: str = "") -> list[Path]:
    """Every figure of a scenario's paper (one column per outcome) into ``folder``; returns the
    PNG paths. The paper's figures module (and matplotlib) is imported here, when first drawn."""
    module = PAPERS[outcomes[0].result.spec.law.kind].figures
    if module is None:
        return []
    paths = []
    for name, draw in importlib.import_module(module).FIGURES.items():
        path = folder / f"{prefix}{name}.png"
        draw(outcomes, path)
        paths.append(path)
    return paths


def write_run(outcome: Outcome, folder: Path) -> None:
    """summary.json, trajectory.npz and the figures of one run into an existing ``folder``."""
    (folder / "summary.json").write_text(json.dumps(summary(outcome), indent=2) + "\n")
    np.savez_compressed(folder / "trajectory.npz", **trajectory(outcome))
    write_figures([outcome], folder)
