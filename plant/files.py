"""Writing result files so that a failure leaves nothing half-written.

* :func:`atomic_file` -- one file written beside its destination and renamed into place (the plant's
  writers, the FMU builder, the reports);
* :func:`check_writable_folder` -- a destination folder checked before any work.

A set of result files moved into place together is :class:`plant.output_folder.OutputFolder`. Both
raise :class:`~plant.errors.OutputError` (an ``OSError``) naming the path and the reason.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from plant.errors import OutputError


def os_reason(exc: OSError) -> str:
    """Why a file operation failed, in words (``"Permission denied"``)."""
    return exc.strerror or type(exc).__name__


def existing_ancestor(path: Path) -> Path:
    """The nearest existing folder at or above ``path``.

    Raises
    ------
    OutputError
        If a component on the way up is a file, not a folder, or a symbolic link to nothing (a folder
        could never be made there).
    """
    current = path.absolute()
    for candidate in (current, *current.parents):
        if candidate.is_symlink() and not candidate.exists():
            raise OutputError(f"'{path}': '{candidate}' is a symbolic link to '{os.readlink(candidate)}', "
                              "which does not exist")
        if candidate.exists():
            if not candidate.is_dir():
                raise OutputError(f"'{path}': '{candidate}' is a file, not a folder")
            return candidate
    return Path(current.anchor)


def check_writable_folder(folder: Path, what: str) -> Path:
    """``folder`` is or can become a folder we can write in (checked by creating a file there).

    Returns the nearest existing ancestor. ``what`` names the flag or argument in messages.
    """
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{what} '{folder}': exists and is not a folder")
    try:
        ancestor = existing_ancestor(folder)
    except OutputError as exc:
        raise OutputError(f"{what} {exc}") from None
    try:
        with tempfile.TemporaryFile(dir=ancestor):
            pass
    except OSError as exc:
        raise OutputError(f"{what} '{folder}': cannot write in '{ancestor}' ({os_reason(exc)})") from None
    return ancestor


@contextlib.contextmanager
def atomic_file(path: str | Path, mode: str = "w", **open_kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; rename it to ``path`` when the block ends
    without an error (missing folders are created then), remove it otherwise."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"'{path}' is a folder; cannot write a file there")
    ancestor = existing_ancestor(path.parent)
    # a new file by exclusive creation, so that it gets the permissions the umask gives (mkstemp's are 0600)
    tmp = str(ancestor / f".{path.name}.{secrets.token_hex(8)}.partial")
    try:
        with open(tmp, mode.replace("w", "x"), **open_kwargs) as fh:
            yield fh
        path.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"'{path}': cannot write ({os_reason(exc)})") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
