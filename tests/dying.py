"""Work items that kill their own worker process with SIGKILL, for the tests of dead workers: a
module of tests/ so that spawned workers import it (tests/ is on their sys.path, as on pytest's).

A worker kills itself only in another process than the one whose pid is ``$DYING_PARENT`` (the
test's), so that a run in the test's own process raises instead of killing it."""

import os
import signal
from pathlib import Path

from formation_mj import sweep

_chunk = sweep._chunk  # the real one, taken before a test puts ``chunk`` in its place


def _die() -> None:
    if os.getpid() == int(os.environ["DYING_PARENT"]):
        raise RuntimeError("dying: asked to kill the test's own process")
    os.kill(os.getpid(), signal.SIGKILL)


def item(task: tuple[str, str | None]) -> str:
    """``(name, marker)``: "always" dies every time, "once" dies while the marker file is absent
    (creating it first), "raise" raises ValueError; any other name is returned."""
    name, marker = task
    if name == "always":
        _die()
    if name == "once" and marker is not None and not Path(marker).exists():
        Path(marker).touch()
        _die()
    if name == "raise":
        raise ValueError("raised in a worker")
    return name


def chunk(jobs: list) -> list[dict]:
    """``sweep._chunk``, but a chunk holding a job of seed ``$DYING_SEED`` dies every time."""
    if any(job.seed == int(os.environ["DYING_SEED"]) for job in jobs):
        _die()
    return _chunk(jobs)
