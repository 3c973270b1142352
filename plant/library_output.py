"""What CasADi prints while it evaluates, held back and passed on as one warning.

CasADi's Python module prints its own warnings and those of the solvers it wraps (SUNDIALS' "the
corrector convergence test failed", "mxstep steps taken", "NaN detected for output ode") through
Python's ``sys.stdout`` and ``sys.stderr`` (``PySys_WriteStdout``/``PySys_WriteStderr``), not through
the process's file descriptors: a capture of the descriptors (the command line's, around a whole
command) does not see them, and a failed integration would print a dozen lines before its one-line
error. :func:`library_output` holds them while a CasADi function runs and then raises one
:class:`LibraryOutput` warning with their text, which the command line shows with ``--verbose`` only.
"""

from __future__ import annotations

import contextlib
import io
import sys
import warnings
from collections.abc import Iterator


class LibraryOutput(UserWarning):
    """What a library printed while it ran (its lines joined)."""


@contextlib.contextmanager
def library_output() -> Iterator[None]:
    """Hold what is printed to ``sys.stdout`` and ``sys.stderr`` within the block; afterwards (also when the
    block raises) warn once with it as a :class:`LibraryOutput`, if anything was printed.

    The streams are put back in a ``finally``; only library calls belong in the block (the caller's own
    prints would be held too).
    """
    held = io.StringIO()
    out, err = sys.stdout, sys.stderr
    sys.stdout = sys.stderr = held
    try:
        yield
    finally:
        sys.stdout, sys.stderr = out, err
        text = " | ".join(line.strip() for line in held.getvalue().splitlines() if line.strip())
        if text:
            warnings.warn(LibraryOutput(text), stacklevel=3)
