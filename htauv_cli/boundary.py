"""The command line's error boundary: every failure becomes one line on stderr and an exit status.

:func:`run_guarded` runs one sub-command with the libraries' own printouts (CasADi, CVODES, OSQP,
FMPy, compilers: C-level writes to the process's stdout and stderr) and Python warnings captured,
so that stdout holds only the command's results and stderr only its progress and its one-line
error. ``--verbose`` shows what was captured; ``--debug`` shows the traceback of an unexpected error.

Exit statuses: 0 success, 1 a run that failed on its own terms (e.g. a mission that ended early)
or an unexpected internal error, 2 a bad flag, file or request, 130 interrupted (Ctrl-C, SIGINT),
141 the reader of stdout went away, 143 terminated (SIGTERM: ``kill``, ``timeout``, a batch scheduler).
The command runs inside :func:`plant.interrupts.stop_signals`: SIGINT and SIGTERM stop it wherever they
land, even where a library took the interruption as its own failure; around it (the streams redirected
and put back, the one line printed) they are held (:func:`plant.interrupts.held`).
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import signal
import sys
import tempfile
import traceback
import warnings
from collections.abc import Callable, Iterator

from plant import interrupts, output_folder
from plant.errors import HtauvError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE, EXIT_TERMINATED = 0, 1, 2, 130, 141, 143

MAX_MESSAGE = 600
"""Longest error message printed (characters); a longer one (a compiler's output) is cut."""


def one_line(text: str) -> str:
    """A message as one line: line breaks become ' | ', runs of blanks one space, at most
    :data:`MAX_MESSAGE` characters."""
    parts = [" ".join(line.split()) for line in str(text).splitlines()]
    line = " | ".join(p for p in parts if p)
    return line if len(line) <= MAX_MESSAGE else line[:MAX_MESSAGE - 25] + " ... (cut; see --verbose)"


def describe_os_error(exc: OSError) -> str:
    """An operating-system error with the path(s) it concerns and its reason, without the errno."""
    reason = exc.strerror or type(exc).__name__
    if exc.filename is not None and exc.filename2 is not None:
        return f"'{exc.filename}' -> '{exc.filename2}': {reason}"
    if exc.filename is not None:
        return f"'{exc.filename}': {reason}"
    return one_line(str(exc)) or reason


class _Captured:
    """Text the libraries wrote to stdout/stderr and the warnings they raised during a command."""

    def __init__(self) -> None:
        self.output = ""
        self.warnings: list[str] = []

    def report(self) -> str:
        lines = [f"warning: {w}" for w in self.warnings]
        if self.output.strip():
            lines.append(self.output.rstrip())
        return "\n".join(lines)


def _real_fd(stream: object) -> int:
    """The file descriptor behind a stream, or -1 if it has none (e.g. a test's capture buffer)."""
    try:
        return int(stream.fileno())  # type: ignore[attr-defined]
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return -1


@contextlib.contextmanager
def captured_library_output(enabled: bool) -> Iterator[_Captured]:
    """Redirect the process's stdout and stderr file descriptors into a temporary file while the
    Python streams keep writing where they did, record Python warnings and silence Python logging.

    C libraries write to the descriptors 1 and 2 directly; the command's own ``print`` and progress
    go through ``sys.stdout`` / ``sys.stderr``, which are re-opened on copies of the original
    descriptors when they are the process's own streams. A library's logging handler made during the
    command (Dask's, when a campaign first imports it) writes to those copies, so its records (e.g. a
    LocalCluster's comms closing after Ctrl-C) are dropped instead; ``--verbose`` lets them through with
    the rest. The toolkit itself does not log.
    """
    captured = _Captured()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if not enabled:
            yield captured
            captured.warnings = [one_line(f"{w.category.__name__}: {w.message}") for w in caught]
            return
        sys.stdout.flush()
        sys.stderr.flush()
        sink = tempfile.TemporaryFile(mode="w+b")  # noqa: SIM115 (read, then closed, in the finally below)
        saved = {fd: os.dup(fd) for fd in (1, 2)}
        streams = {"stdout": sys.stdout, "stderr": sys.stderr}
        logging_disabled = logging.root.manager.disable
        try:
            logging.disable(logging.CRITICAL)
            for fd in (1, 2):
                os.dup2(sink.fileno(), fd)
            for name, fd in (("stdout", 1), ("stderr", 2)):
                if _real_fd(streams[name]) == fd:
                    original = streams[name]
                    setattr(sys, name, io.TextIOWrapper(os.fdopen(os.dup(saved[fd]), "wb", buffering=0),
                                                        encoding=getattr(original, "encoding", None) or "utf-8",
                                                        errors="replace", line_buffering=True,
                                                        write_through=True))
            yield captured
        finally:
            logging.disable(logging_disabled)
            for name in ("stdout", "stderr"):
                current = getattr(sys, name)
                current.flush()
                if current is not streams[name]:
                    current.close()
                    setattr(sys, name, streams[name])
            for fd in (1, 2):
                os.dup2(saved[fd], fd)
                os.close(saved[fd])
            sink.seek(0)
            captured.output = sink.read().decode("utf-8", errors="replace")
            sink.close()
            captured.warnings = [one_line(f"{w.category.__name__}: {w.message}") for w in caught]


def stopped_by(exc: BaseException | None = None) -> int | None:
    """The signal that stopped the command: the one recorded (:func:`plant.interrupts.pending`), that of an
    :class:`~plant.interrupts.Interrupted`, SIGINT for any other ``KeyboardInterrupt``; None if none did."""
    signum = interrupts.pending()
    if signum is None and isinstance(exc, interrupts.Interrupted):
        signum = exc.signum
    if signum is None and isinstance(exc, KeyboardInterrupt):
        signum = signal.SIGINT
    return signum


def interrupted_line(prefix: str, signum: int, what: str) -> str:
    """``PREFIX: interrupted; WHAT`` for SIGINT, ``PREFIX: terminated (SIGTERM); WHAT`` for SIGTERM."""
    how = "interrupted" if signum == signal.SIGINT else f"terminated ({interrupts.signal_name(signum)})"
    return f"{prefix}: {how}; {what}"


def results_written(mark: int) -> str | None:
    """``"its results are in 'DIR'"``: the folders a stopped command's results were moved into (all of each
    folder's files are in), after the first ``mark`` of :func:`plant.output_folder.committed`; None if none."""
    folders = output_folder.committed()[mark:]
    if not folders:
        return None
    return "its results are in " + ", ".join(f"'{f}'" for f in dict.fromkeys(folders))


def _failure(prefix: str, exc: BaseException, debug: bool, written: str | None) -> tuple[int, str]:
    """The exit status and the one line of a command that raised ``exc`` (``written``: where its results are,
    for a signal's line, if any were moved in)."""
    signum = stopped_by(exc)
    if signum is not None:
        return 128 + signum, interrupted_line(prefix, signum, written or "nothing was written")
    if isinstance(exc, HtauvError):
        return EXIT_BAD_INPUT, f"{prefix}: error: {one_line(str(exc))}"
    if isinstance(exc, BrokenPipeError):
        return EXIT_BROKEN_PIPE, ""
    if isinstance(exc, OSError):
        return EXIT_BAD_INPUT, f"{prefix}: error: {describe_os_error(exc)}"
    if isinstance(exc, MemoryError):
        return EXIT_BAD_INPUT, f"{prefix}: error: out of memory: the request is too large"
    if debug:
        return EXIT_FAILED, "".join(traceback.format_exception(exc)).rstrip()
    return EXIT_FAILED, (f"{prefix}: internal error: {type(exc).__name__}: {one_line(str(exc))} "
                         "(please report it; --debug shows the traceback)")


def run_guarded(command: str, func: Callable[[], int], *, debug: bool = False, verbose: bool = False) -> int:
    """Run ``func`` (one sub-command) behind the boundary; return its exit status.

    Parameters
    ----------
    command : str
        The sub-command's name, quoted as ``htauv COMMAND: error: ...``.
    func : callable
        Returns the command's exit status.
    debug : bool
        Print the traceback of an unexpected error.
    verbose : bool
        Let the libraries' printouts through, and print the warnings raised.
    """
    prefix = f"htauv {command}"
    status: int
    message = ""
    # The signals are held but in the command itself: one that comes while the streams are redirected or
    # put back, or while the one line is printed, is recorded only (one that came before the command
    # raises as it starts; one after its status is decided is ignored).
    mark = len(output_folder.committed())
    with interrupts.held(), interrupts.stop_signals():
        with captured_library_output(not verbose) as captured:
            try:
                with interrupts.released():
                    status = int(func() or 0)
                # a library took a signal as its own failure and went on (unless the command said it stopped)
                signum = interrupts.pending()
                if signum is not None and status != 128 + signum:
                    status = 128 + signum
                    message = interrupted_line(prefix, signum,
                                               results_written(mark) or "its results may be incomplete")
            except Exception as exc:  # noqa: BLE001 (the boundary: anything unexpected still becomes one line)
                status, message = _failure(prefix, exc, debug, results_written(mark))
            except KeyboardInterrupt as exc:
                status, message = _failure(prefix, exc, debug, results_written(mark))
        if status == EXIT_BROKEN_PIPE:
            # The reader (e.g. `| head`) went away: stop quietly, as Unix tools do.
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return status
        if verbose:
            report = captured.report()
            if report:
                print(report, file=sys.stderr)
        if message:
            print(message, file=sys.stderr)
        return status
