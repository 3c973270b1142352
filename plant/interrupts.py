"""Interruptions by SIGINT (Ctrl-C) and SIGTERM that stop the work wherever they land.

Python turns a signal into an exception that its handler raises in the main thread. A C library that
calls back into Python catches that exception and reports a failure of its own instead: CasADi's
integrators look for Ctrl-C in their right-hand-side callback and fail with "rhs failed:
KeyboardInterrupt", which would become a solver error or a recorded plant failure; OSQP takes SIGINT
itself while it solves and returns the status "interrupted". So :func:`stop_signals` installs handlers
that record the signal before they raise :class:`Interrupted`, and the code that turns a library's
failure into an error or a result calls :func:`check` first, which raises the recorded interruption
instead (:meth:`plant.simulate.CasadiPlant.advance`, :func:`plant.simulate.simulate`, the closed loop
at every sample, a campaign before it stores a row). Around a library call that would swallow the
exception (a plant's integration step), :func:`deferred` holds the raise until the call returns, so the
library neither fails nor prints its failure; :func:`held` records a signal without raising it at all,
for code that must run to its end (imports, moving results into place), and :func:`released` lets it
raise again inside such a block.

Only the first signal raises; a later one (Ctrl-C pressed twice) is recorded and otherwise ignored,
so that the cleanup the first started (worker processes stopped, temporary folders removed) runs to
its end. The command line runs every command inside :func:`stop_signals`; a script may do the same.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop a command: Ctrl-C, and what ``kill``, ``timeout`` and batch schedulers send."""


def signal_name(signum: int) -> str:
    """``"SIGINT"``, ``"SIGTERM"``, ...; ``"signal N"`` for a number without a name."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class Interrupted(KeyboardInterrupt):
    """The work was stopped by a signal.

    A ``KeyboardInterrupt``, so that everything that cleans up after Ctrl-C does so after SIGTERM too.

    Attributes
    ----------
    signum : int
        The signal (``signal.SIGINT``, ``signal.SIGTERM``).
    """

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal_name(signum))
        self.signum = int(signum)

    @property
    def exit_status(self) -> int:
        """The shell's status of a process stopped by the signal: 128 + its number (130, 143)."""
        return 128 + self.signum


class _State:
    """What the handlers of :func:`stop_signals` recorded (one set per process, used from the main thread)."""

    active = 0
    pending: int | None = None
    raised = False
    deferring = 0


def pending() -> int | None:
    """The signal recorded since :func:`stop_signals` was entered, or None."""
    return _State.pending


def check() -> None:
    """Raise :class:`Interrupted` if a signal was recorded (a library may have swallowed its exception).

    Raises
    ------
    Interrupted
    """
    if _State.pending is not None:
        _State.raised = True
        raise Interrupted(_State.pending)


def interrupt(signum: int) -> None:
    """Raise :class:`Interrupted` for a signal a library took itself and reported (OSQP's status
    "interrupted"), recorded as if the handler had seen it.

    Raises
    ------
    Interrupted
    """
    if _State.active and _State.pending is None:
        _State.pending = int(signum)
        _State.raised = True
    raise Interrupted(signum)


class _Deferred:
    """The block of :func:`deferred` (a class: entered once per plant step, it must cost little)."""

    def __enter__(self) -> None:
        _State.deferring += 1

    def __exit__(self, *exc: object) -> None:
        _State.deferring -= 1
        if not _State.deferring and _State.pending is not None and not _State.raised:
            _State.raised = True
            raise Interrupted(_State.pending)


_DEFERRED = _Deferred()


def deferred() -> _Deferred:
    """A block in which a signal is recorded and raised as :class:`Interrupted` only at the block's end:
    for a call into a library that would catch the exception and fail (CasADi's integrators).

    Example: ``with interrupts.deferred(): x_next = step(x, u, p)``.
    """
    return _DEFERRED


class _Held:
    """The block of :func:`held` (``release=False``) or :func:`released`: it puts back the holding depth
    it found at its end, rather than counting down, so that a signal raised while a block is entered
    leaves the depth to the enclosing block's end."""

    def __init__(self, release: bool) -> None:
        self._release = release
        self._saved: int | None = None  # None: outside the main thread, where no handler runs

    def __enter__(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        self._saved = _State.deferring
        _State.deferring = 0 if self._release else _State.deferring + 1
        if not _State.deferring and _State.pending is not None and not _State.raised:
            _State.raised = True  # recorded while held: it raises now that the block lets it
            raise Interrupted(_State.pending)

    def __exit__(self, *exc: object) -> None:
        if self._saved is not None:
            _State.deferring, self._saved = self._saved, None


def held() -> _Held:
    """A block in which a signal is recorded and never raised, for code that must run to its end:
    imports (a ``KeyboardInterrupt`` raised inside one can surface as an ``ImportError``), moving results
    into place, restoring the process's streams. After it, :func:`pending` tells whether one came; it
    raises at the next :func:`check`, at the end of a :func:`deferred` block or where :func:`released` lets
    it.

    The command line holds the signals from its start (its imports under a handler of its own that only
    records) and releases them for the command alone.
    """
    return _Held(release=False)


def released() -> _Held:
    """A block inside :func:`held` in which a signal raises where it lands again; one recorded while held
    raises as the block is entered."""
    return _Held(release=True)


def _handle(signum: int, frame: FrameType | None) -> None:
    if _State.pending is None:
        _State.pending = int(signum)
    if not (_State.raised or _State.deferring):
        _State.raised = True
        raise Interrupted(signum)


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """Handle SIGINT and SIGTERM inside the block: the first raises :class:`Interrupted` (recorded for
    :func:`check`), later ones are recorded only. The previous handlers come back at the end, and the
    record is cleared.

    Outside the main thread (where Python cannot set handlers) the block runs with the handlers as they are.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if not _State.active:
        _State.pending, _State.raised = None, False
    previous = {s: signal.signal(s, _handle) for s in STOP_SIGNALS}
    _State.active += 1
    try:
        yield
    finally:
        _State.active -= 1
        for s, handler in previous.items():
            signal.signal(s, handler)
        if not _State.active:
            _State.pending, _State.raised = None, False

