"""Write a run's files: summary.json, trajectory.npz (columnar), PNG figures.

Folders are written beside their destination and moved into place when complete, so an error or an
interrupt never leaves a half-written output folder; formation-mj replaces only a folder that carries
its mark (``.formation-mj``) and holds nothing but the files the mark lists.
"""

import functools
import importlib
import json
import os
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

# formation-mj's own mark on a folder it wrote: the files it wrote there, one per line. A folder
# is replaced only when it holds this mark and nothing else than the files the mark lists.
MARKER = ".formation-mj"
RRD_MAGIC = b"RRF"  # the first bytes of a rerun recording


def _owned(folder: Path) -> list[str] | None:
    """The files formation-mj wrote in ``folder`` (from its mark), or None without a mark."""
    mark = folder / MARKER
    if not mark.is_file() or mark.is_symlink():
        return None
    try:
        return mark.read_text(encoding="utf-8").split("\n")
    except (OSError, UnicodeDecodeError):
        return None


def _probe(folder: Path, path: Path, flag: str) -> None:
    """Create and remove a file in ``folder``: the only test of write access that holds for every
    user and file system (permission bits say nothing to root, nor of /proc or a read-only mount)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".formation-mj-probe.", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise FormationError(f"{flag} {path}: cannot write in {folder} ({exc.strerror})") from None


def _writable_ancestor(path: Path, flag: str) -> None:
    """The nearest existing folder above ``path`` is a folder we may write in."""
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise FormationError(f"{flag} {path}: {ancestor} is not a folder")
    _probe(ancestor, path, flag)


def _one_line(check):
    """A path check whose OSError (a name too long, a folder we may not look into) is one line."""

    @functools.wraps(check)
    def checked(path, flag: str = check.__defaults__[0], *rest):
        try:
            return check(path, flag, *rest)
        except OSError as exc:
            raise FormationError(f"{flag} {path}: {exc.strerror or exc}") from None

    return checked


@_one_line
def check_destination(out: Path | str, flag: str = "--out") -> Path:
    """The real folder (symlinks followed) that ``out`` names, if we may create or replace it, or
    a FormationError saying why not.

    An existing folder is replaced only if it is empty, or formation-mj's mark lists every file in it.
    """
    if str(out).strip() == "":
        raise FormationError(f"{flag}: an empty path names no folder")
    out = Path(out).expanduser()
    real = Path(os.path.realpath(out))
    if real in (Path.cwd().resolve(), Path.home().resolve(), Path(real.anchor)):
        raise FormationError(f"{flag} {out}: refusing to replace the current, home or root folder")
    if real.exists() and not real.is_dir():
        raise FormationError(f"{flag} {out}: exists and is not a folder")
    if os.path.ismount(real):  # it cannot be renamed into place: give a folder inside it
        raise FormationError(f"{flag} {out}: is a mount point; name a folder inside it")
    if real.is_dir():
        entries = sorted(p.name for p in real.iterdir())
        owned = _owned(real)
        if entries and owned is None:
            raise FormationError(f"{flag} {out}: folder exists and is not a formation-mj output")
        foreign = [e for e in entries if e != MARKER and e not in (owned or [])]
        if foreign:
            raise FormationError(
                f"{flag} {out}: holds {foreign[0]!r}, which formation-mj did not write "
                "(move it away to replace this output)"
            )
        _probe(real.parent, out, flag)  # the new output is staged beside the old one
    else:
        _writable_ancestor(real, flag)
    return real


@_one_line
def check_recording(path: Path | str, flag: str = "--rerun", head: bytes = b"",
                    what: str = "a rerun recording") -> Path:  # fmt: skip
    """The file a rerun recording (or, with ``head`` and ``what``, another file formation-mj
    writes whole: a JUnit report) may be written to: a new file, or an earlier one of its kind.

    Raises:
        FormationError: an empty path, a folder, a file of another kind, or no write access.
    """
    head = head or RRD_MAGIC
    if str(path).strip() == "":
        raise FormationError(f"{flag}: an empty path names no file")
    path = Path(path).expanduser()
    real = Path(os.path.realpath(path))
    if real.is_dir():
        raise FormationError(f"{flag} {path}: is a folder")
    if real.exists():
        with real.open("rb") as f:
            start = f.read(len(head))
        if not real.is_file() or start != head:
            raise FormationError(f"{flag} {path}: exists and is not {what}")
    if not real.parent.is_dir():
        raise FormationError(f"{flag} {path}: its folder does not exist")
    _probe(real.parent, path, flag)  # the recording is staged beside it
    return real


@contextmanager
def staged_file(path: Path | str, flag: str = "--rerun", head: bytes = b"",
                what: str = "a rerun recording") -> Iterator[Path]:  # fmt: skip
    """A temporary file beside ``path`` that replaces it when the block completes."""
    real = check_recording(path, flag, head, what)
    fd, name = tempfile.mkstemp(prefix=f".{real.name}.", dir=real.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.chmod(tmp, 0o644)
    os.replace(tmp, real)


def install(folder: Path, out: Path | str, flag: str = "--out") -> None:
    """Mark ``folder`` as ours and put it in the place of ``out`` (which it replaces, if ours).

    The old output is moved aside before the new one is moved in, and removed after: an interrupt
    leaves the old output or the new one, whole.
    """
    real = check_destination(out, flag)  # nothing foreign arrived while the run ran
    mark(folder)
    old = None
    try:
        if real.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{real.name}.old.", dir=real.parent))
            real.rename(old / real.name)
        folder.rename(real)
    except BaseException:
        if old is not None and not real.exists():  # put the old output back
            (old / real.name).rename(real)
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextmanager
def staged(out: Path | str, flag: str = "--out") -> Iterator[Path]:
    """A temporary folder that replaces ``out`` when the block completes, and vanishes if it fails
    or is interrupted: the old output stays whole, or the new one is there whole."""
    real = check_destination(out, flag)
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{real.name}.", dir=real.parent))
    except OSError as exc:
        raise FormationError(f"{flag} {out}: cannot write there ({exc.strerror})") from None
    tmp.chmod(0o755)  # mkdtemp makes it private; a report is for others to read
    try:
        yield tmp
        install(tmp, out, flag)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def work_folder(out: Path | str, flag: str = "--out") -> Path:
    """The folder beside ``out`` where a long job (a sweep) keeps its work until it completes:
    ``.NAME.work``, kept when the job is interrupted, so that it can be resumed."""
    real = check_destination(out, flag)
    work = real.parent / f".{real.name}.work"
    if work.exists() and not (work.is_dir() and _owned(work) is not None):
        raise FormationError(f"{flag} {out}: {work} exists and is not formation-mj's work folder")
    return work


def mark(folder: Path) -> None:
    """Put formation-mj's mark on a folder it is writing (to be installed later)."""
    written = sorted(p.name for p in folder.iterdir() if p.name != MARKER)
    (folder / MARKER).write_text("\n".join(written), encoding="utf-8")


def trajectory(outcome: Outcome) -> dict[str, np.ndarray]:
    """Columns of the run decimated to the scenario's record period, plus the claim signals."""
    r = outcome.result
    k = decimation(r)
    cols = {"t": r.recording.t[k]}
    # every column but the physics steps' trace (ground truth for the metrics, between the rows)
    cols.update({name: v[k] for name, v in r.recording.columns.items() if name != "between"})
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


def write_run(outcome: Outcome, folder: Path, figures: bool = True) -> None:
    """summary.json, trajectory.npz and (unless not ``figures``) the figures of one run into an
    existing ``folder``; the numbers first, the figures (the slow part) last."""
    (folder / "summary.json").write_text(json.dumps(summary(outcome), indent=2) + "\n")
    np.savez_compressed(folder / "trajectory.npz", **trajectory(outcome))
    if figures:
        write_figures([outcome], folder)
