"""The toolkit's exception hierarchy.

Every error a user can trigger is a subclass of :class:`HtauvError`, and each
also subclasses the built-in exception that best describes it, so callers may
catch either ``HtauvError`` or, for example, ``ValueError``.
"""

from __future__ import annotations


class HtauvError(Exception):
    """Base class of every error raised by the toolkit."""


class ParameterError(HtauvError, ValueError):
    """A parameter set, setting file or argument value is invalid."""


class TrimError(HtauvError, ValueError):
    """No steady glide exists for the requested conditions."""


class LinearizationError(HtauvError, ValueError):
    """A linearisation was requested at a point that does not qualify."""


class SolverError(HtauvError, RuntimeError):
    """A numerical solver (integrator, root finder, QP) failed."""


class DataError(HtauvError, ValueError):
    """A data table (CSV) is malformed."""


class FMUError(HtauvError, RuntimeError):
    """Building, loading or stepping an FMU failed."""


class OutputError(HtauvError, OSError):
    """A result cannot be written where it was asked to go (a file in the way, no permission)."""


class ExecutorError(HtauvError, RuntimeError):
    """The executor of a campaign cannot be started or lost its work (a Dask scheduler out of reach,
    a worker process that died)."""
