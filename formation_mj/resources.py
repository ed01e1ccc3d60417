"""Locate the MJCF and scenario files, in a source checkout and in an installed wheel alike."""

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def data_dir(kind: str) -> Path:
    """Folder of the bundled ``mjcf`` or ``scenarios`` files.

    The wheel carries them under ``formation_mj/_data``; a source checkout (or an editable install)
    keeps them at the top of the repository.
    """
    for candidate in (_PACKAGE / "_data" / kind, _PACKAGE.parent / kind):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"formation_mj data folder {kind!r} not found beside {_PACKAGE}")


def mjcf_path(name: str) -> Path:
    """Path of ``mjcf/NAME.xml``."""
    return data_dir("mjcf") / f"{name}.xml"
