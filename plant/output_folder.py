"""A set of result files moved into their folder together, so that a failure leaves nothing half-written.

:class:`OutputFolder` checks the destination before any work, has the files written into a temporary
folder next to it, and moves them into place together at the end. On any failure (or Ctrl-C) the
temporary folder is removed: nothing new is left and files that were there are untouched (also after a
signal that a library took as its own failure: :func:`plant.interrupts.check` before the move). Inside
:func:`plant.interrupts.stop_signals` a signal during the move is held until all the files are in. The
commands' ``--out`` folders and a campaign's replay folder use it; errors are
:class:`~plant.errors.OutputError` (an ``OSError``) naming the path and the reason.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from plant import interrupts
from plant.errors import OutputError
from plant.files import check_writable_folder, os_reason

if TYPE_CHECKING:
    from typing_extensions import Self


_COMMITTED: list[Path] = []
"""Every destination an :class:`OutputFolder` moved its results into, in this process, in order."""


def committed() -> tuple[Path, ...]:
    """The destinations whose results were moved in so far (in this process, oldest first): after a
    signal, what a command did write."""
    return tuple(_COMMITTED)


def _umask() -> int:
    """The process's file-creation mask (read by setting it and setting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputFolder:
    """The result files of one command, moved into ``destination`` together at the end.

    Parameters
    ----------
    destination : str or Path
        The folder the results go to; it and its parents are created at the end if missing.
    names : sequence of str
        The file names that will be written (checked before any work: none may be a folder).
    what : str
        How the destination is named in messages (e.g. ``"--out"``).

    Use as a context manager; inside, :meth:`path` gives the temporary path of a result file::

        with OutputFolder(args.out, ["simulation.csv", "simulation.png"], what="--out") as out:
            result.to_csv(out.path("simulation.csv"))
        # here both files are in args.out, or, after an error, neither is
    """

    def __init__(self, destination: str | Path, names: Sequence[str] = (), *, what: str = "output folder") -> None:
        self.destination = Path(destination)
        self.what = what
        self.ancestor = check_writable_folder(self.destination, what)
        for name in names:
            self._check_name(name)
        self._tmp: Path | None = None
        self.written: list[Path] = []

    def _check_name(self, name: str) -> None:
        target = self.destination / name
        if Path(name).name != name:
            raise OutputError(f"{self.what} '{self.destination}': result name '{name}' is not a plain file name")
        if target.is_dir():
            raise OutputError(f"{self.what} '{self.destination}': '{target}' is a folder; the result file "
                              f"'{name}' cannot be written there")

    def __enter__(self) -> Self:
        parent = self.destination.parent if self.destination.exists() else self.ancestor
        try:
            self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.destination.name or 'out'}.", suffix=".partial",
                                              dir=parent))
            os.chmod(self._tmp, 0o777 & ~_umask())  # mkdtemp's 0700 would become the destination's
        except OSError as exc:
            raise OutputError(f"{self.what} '{self.destination}': cannot write in '{parent}' "
                              f"({os_reason(exc)})") from None
        return self

    def path(self, name: str) -> Path:
        """Where to write the result file ``name`` now (inside the temporary folder)."""
        if self._tmp is None:
            raise OutputError("the output folder is not open (use it in a 'with' block)")
        self._check_name(name)
        return self._tmp / name

    @property
    def folder(self) -> Path:
        """The temporary folder itself, for writers that take a folder."""
        if self._tmp is None:
            raise OutputError("the output folder is not open (use it in a 'with' block)")
        return self._tmp

    def final(self, name: str) -> Path:
        """Where the result file ``name`` will be once the folder is committed."""
        return self.destination / name

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        tmp, self._tmp = self._tmp, None
        if tmp is None:
            return
        try:
            if exc_type is None:
                interrupts.check()  # a signal a library took as its own failure: the results are not whole
                with interrupts.held():  # all the files or none: a signal now is acted on after the move
                    self._commit(tmp)
                    _COMMITTED.append(self.destination)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def _commit(self, tmp: Path) -> None:
        files = sorted(p for p in tmp.iterdir())
        for f in files:
            self._check_name(f.name)
        try:
            if not self.destination.exists():
                self.destination.parent.mkdir(parents=True, exist_ok=True)
                os.rename(tmp, self.destination)
                self.written = [self.destination / f.name for f in files]
                return
            for f in files:
                os.replace(f, self.destination / f.name)
                self.written.append(self.destination / f.name)
        except OSError as exc:
            raise OutputError(f"{self.what} '{self.destination}': cannot move the results into place "
                              f"({os_reason(exc)})") from None
