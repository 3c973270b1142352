"""The toolkit's exception hierarchy.

Every error a user can trigger is a subclass of :class:`HtauvError`, and each
also subclasses the built-in exception that best describes it, so callers may
catch either ``HtauvError`` or, for example, ``ValueError``. The errors of the FMU layer
(:mod:`fmu.errors`) and of the campaign executors (:mod:`controller.campaign.executors`) live with
their code and subclass :class:`HtauvError` too.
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


class PlantStepError(SolverError):
    """A sampled plant (:class:`plant.simulate.Plant`) failed to advance one sample: its integrator
    gave up, or an FMU's step failed. A closed loop records it as the run's end, not as a bug."""


class DataError(HtauvError, ValueError):
    """A data table (CSV) is malformed."""


class OutputError(HtauvError, OSError):
    """A result cannot be written where it was asked to go (a file in the way, no permission)."""
