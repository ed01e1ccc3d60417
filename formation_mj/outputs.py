"""Write a run's files: summary.json, trajectory.npz (columnar), PNG figures.

Folders are written beside their destination and moved into place when complete, so an error never
leaves a half-written output folder.
"""

import json
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from formation_mj import plots
from formation_mj.evaluate import Outcome


@contextmanager
def staged(out: Path) -> Iterator[Path]:
    """A temporary folder that replaces ``out`` when the block completes, and vanishes if it fails."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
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
    every = max(1, round(r.spec.run.record_period / r.period))
    cols = {"t": r.recording.t[::every]}
    cols.update({k: v[::every] for k, v in r.recording.columns.items()})
    cols.update({k: v[::every] for k, v in outcome.series.items()})
    return cols


def write_run(outcome: Outcome, folder: Path) -> None:
    """summary.json, trajectory.npz and the figures of one run into an existing ``folder``."""
    (folder / "summary.json").write_text(json.dumps(outcome.summary(), indent=2) + "\n")
    np.savez_compressed(folder / "trajectory.npz", **trajectory(outcome))
    plots.write_all([outcome], folder)
