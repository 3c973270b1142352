"""The variables of a model's FMU: names, units, value references, causality, start values and ranges.

Everything here derives from the :class:`~plant.model.GliderModel`: the names, units and descriptions of
its states, inputs and outputs, and the parameter metadata of ``model.parameter_specs`` (range and
tunability). Value references (the same in FMI 2.0 and 3.0), one contiguous range per kind in this
order, which the FMI layer in ``fmu/c`` relies on (:meth:`FMULayout.value_reference_ranges`)::

    0                       time (independent variable)
    1 .. nx                 states (causality output when the state is also a model output)
    nx+1 .. 2nx             state derivatives der(<state>)
    2nx+1 .. 2nx+nu         inputs
    then                    outputs that are not states (calculated)
    then                    parameters (fixed or tunable)
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from fmu.errors import FMUError
from plant import units
from plant.errors import ParameterError
from plant.model import GliderModel
from plant.params import field_of
from plant.validate import check_vector

VARIABLE_KINDS = ("time", "state", "derivative", "input", "output", "parameter")
"""Kinds of FMU variable, in the order of their value-reference ranges."""

DEFAULT_GLIDE_ANGLE_DEG = 30.0
"""Glide angle (deg) of the default start state of vehicles that need one besides the net buoyancy."""

_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def default_identifier(name: str) -> str:
    """The FMU's model identifier made from a parameter set's ``name``: every character that is not an
    ASCII letter, digit or '_' becomes '_', and a leading digit gets an ``m_`` prefix."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name) or "model"
    return f"m_{ident}" if ident[0].isdigit() else ident


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes
    ----------
    name, unit, description : str
        As in the model (``unit`` is ``""`` for dimensionless).
    vr : int
        Value reference.
    kind : {"time", "state", "derivative", "input", "output", "parameter"}
    causality, variability : str
        FMI causality and variability.
    start : float or None
        Start value (None for calculated variables).
    index : int
        Position in the model's vector of this kind (state, input, output row of ``h``, parameter).
    minimum, maximum : float
        Allowed range (parameters; +-inf when unbounded).
    min_open : bool
        Whether ``minimum`` itself is excluded.
    """

    name: str
    unit: str
    description: str
    vr: int
    kind: str
    causality: str
    variability: str
    start: float | None
    index: int
    minimum: float = -math.inf
    maximum: float = math.inf
    min_open: bool = False


@dataclass(frozen=True)
class FMULayout:
    """The variables of the FMU of one model, in value-reference order, and what they map to."""

    model_identifier: str
    variables: tuple[Variable, ...]
    state_output_rows: tuple[int, ...]
    """For each state, its row in ``h`` if the state is also an output, else -1."""
    output_rows: tuple[int, ...]
    """Rows in ``h`` of the outputs that are not states, in value-reference order."""

    def by_kind(self, kind: str) -> list[Variable]:
        """The variables of one kind (see :data:`VARIABLE_KINDS`), in value-reference order."""
        return [v for v in self.variables if v.kind == kind]

    def vr(self, name: str) -> int:
        """Value reference of a variable by name; ``FMUError`` listing the names if unknown."""
        for v in self.variables:
            if v.name == name:
                return v.vr
        raise FMUError(f"unknown FMU variable '{name}'; expected one of: {', '.join(v.name for v in self.variables)}")

    def value_reference_ranges(self) -> dict[str, tuple[int, int]]:
        """``{kind: (first, end)}``: the half-open value-reference range of each kind of :data:`VARIABLE_KINDS`.

        The ranges tile ``0 .. end`` of the last kind in the order of :data:`VARIABLE_KINDS` (an empty
        kind starts and ends where the previous one ends): the FMI layer in ``fmu/c`` tells the kind of
        a value reference by comparing it with the first value reference of each kind.

        Raises
        ------
        FMUError
            If a kind is not one contiguous range, starts elsewhere than where the previous kind
            ends, or a variable has a kind not in :data:`VARIABLE_KINDS`.
        """
        unknown = sorted({v.kind for v in self.variables} - set(VARIABLE_KINDS))
        if unknown:
            raise FMUError(f"FMU variable kind '{unknown[0]}' is not one of {', '.join(VARIABLE_KINDS)}")
        ranges = {}
        end = 0
        previous = "the start"
        for kind in VARIABLE_KINDS:
            vrs = sorted(v.vr for v in self.variables if v.kind == kind)
            if vrs and vrs[0] != end:
                raise FMUError(f"the value references of kind '{kind}' must start at {end}, right after "
                               f"{previous}; got {vrs[0]}")
            if vrs != list(range(end, end + len(vrs))):
                raise FMUError(f"the value references of kind '{kind}' must be one contiguous range "
                               f"{end}..{end + len(vrs) - 1}; got {', '.join(map(str, vrs))}")
            ranges[kind] = (end, end + len(vrs))
            end += len(vrs)
            previous = f"those of kind '{kind}'"
        return ranges


def parse_unit(unit: str) -> dict[str, int]:
    """Exponents of the base units of an FMU variable's unit (:func:`plant.units.parse_unit`).

    Raises
    ------
    FMUError
        For a unit the FMU cannot declare (a factor that is not a base unit, a non-integer exponent).
    """
    try:
        return units.parse_unit(unit)
    except ParameterError as exc:
        raise FMUError(str(exc)) from None


def derivative_unit(unit: str, names: Iterable[str] = ()) -> str:
    """The unit of the derivative variable of a state in ``unit``.

    Parameters
    ----------
    unit : str
        The state's unit (:mod:`plant.units`), e.g. ``"m"``, ``"N"``, ``"J"``.
    names : iterable of str, optional
        Unit strings the model already uses, in order of preference: the first of the same dimension
        names the derivative (``"J"`` -> ``"W"`` when the model has a power in W, ``"N"`` -> ``"N/s"``
        when it has a rate limit in N/s), so that one dimension has one name in the FMU's unit
        definitions. Without one of that dimension, :func:`plant.units.derivative_unit`
        (``"m"`` -> ``"m/s"``, ``"N"`` -> ``"kg m/s^3"``).

    Raises
    ------
    FMUError
        For a unit the FMU cannot declare.
    """
    try:
        exps = units.parse_unit(unit)
        exps["s"] = exps.get("s", 0) - 1
        wanted = {k: v for k, v in exps.items() if v != 0}
        for name in names:
            if units.parse_unit(name) == wanted:
                return name
        return units.derivative_unit(unit)
    except ParameterError as exc:
        raise FMUError(str(exc)) from None


def is_tunable(name: str) -> bool:
    """Whether a parameter (``"section.key"`` or a table cell ``"section.key[row].column"``, of any vehicle
    kind) may be changed after initialisation.

    Read from the ``tunable`` metadata of the parameter dataclass fields (:mod:`plant.params`): the
    hydrodynamic coefficients and the water column (density, temperature gradient, currents, hull
    compressibility) are tunable (what a user fits, re-fits or meets during a run); masses, geometry,
    actuator limits, time constants and table depths are fixed (they set the structure).

    Raises
    ------
    ParameterError
        If no vehicle kind has a parameter of that name.
    """
    _, f, column = field_of(name)
    return bool(column.tunable if column is not None else f.metadata["tunable"])


def steady_dive_start(model: GliderModel) -> tuple[np.ndarray, np.ndarray]:
    """A steady dive at half the heavy net buoyancy: ``(x0, u0)``, shapes (nx,), (nu,)."""
    from plant.trim import steady_glide

    lo_hi = model.actuator_state_bounds[model.buoyancy_state]
    m0 = 0.5 * model.net_buoyancy(lo_hi[1])
    try:
        trim = steady_glide(model, net_buoyancy=m0)
    except ParameterError:  # the vehicle needs a second quantity fixed (no elevator to default to zero)
        trim = steady_glide(model, net_buoyancy=m0, glide_angle=math.radians(DEFAULT_GLIDE_ANGLE_DEG))
    return np.asarray(trim.x, dtype=float), np.asarray(trim.u, dtype=float)


def default_start(model: GliderModel) -> tuple[np.ndarray, np.ndarray]:
    """Start state and input of the FMU when none are given: at rest at the surface, neutral
    (:meth:`~plant.model.GliderModel.rest_state`), every input zero.

    Returns
    -------
    x0 : numpy.ndarray, shape (nx,)
    u0 : numpy.ndarray, shape (nu,)
    """
    return model.rest_state(), np.zeros(model.nu)


def _state_output_rows(model: GliderModel) -> tuple[list[int], list[int]]:
    """Rows of ``h`` of each state that is also an output (-1 if none), and the rows of the other outputs.

    An output is a state's when it has the state's name and is the very same expression.
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    y = model.h(x, u, p)
    state_rows = [-1] * model.nx
    for j, name in enumerate(model.output_names):
        if name in model.state_names:
            i = model.state_index(name)
            if not ca.is_equal(y[j], x[i]):
                raise FMUError(f"output '{name}' has the name of a state but is not that state")
            state_rows[i] = j
    output_rows = [j for j, name in enumerate(model.output_names) if name not in model.state_names]
    return state_rows, output_rows


def layout(model: GliderModel, *, x0: Sequence[float] | None = None, u0: Sequence[float] | None = None,
           tunable: Iterable[str] | None = None, model_identifier: str | None = None) -> FMULayout:
    """The FMU variables of a model: names, units, value references, causality, start values.

    Parameters
    ----------
    model : GliderModel
    x0 : array_like, shape (nx,), optional
        Start values of the states (SI units); default :func:`default_start` (at rest, neutral).
    u0 : array_like, shape (nu,), optional
        Start values of the inputs; default zero.
    tunable : iterable of str, optional
        Names of the tunable parameters; default those whose metadata says so
        (``model.parameter_specs``, see :func:`is_tunable`).
    model_identifier : str, optional
        C identifier of the FMU (default: the parameter set's name).

    Raises
    ------
    ParameterError
        For malformed start values, unknown tunable names or a bad identifier.
    FMUError
        If an output shares a state's name but is not that state.
    """
    ident = model_identifier if model_identifier is not None else default_identifier(model.params.name)
    if not isinstance(ident, str) or not _IDENTIFIER.match(ident):
        raise ParameterError(f"The 'model_identifier' must be a C identifier (letters, digits, '_'; not starting "
                             f"with a digit). Got {ident!r} instead.")
    xs = None if x0 is None else check_vector("x0", x0, model.nx, model.state_names)
    us = None if u0 is None else check_vector("u0", u0, model.nu, model.input_names)
    if xs is None or us is None:
        x_trim, u_trim = default_start(model)
        xs = x_trim if xs is None else xs
        us = u_trim if us is None else us
    if tunable is None:
        tunable_set = {s.name for s in model.parameter_specs if s.tunable}
    else:
        tunable_set = set(tunable)
        unknown = tunable_set - set(model.parameter_names)
        if unknown:
            raise ParameterError(f"unknown tunable parameter(s) {', '.join(sorted(unknown))}; expected names from: "
                                 f"{', '.join(model.parameter_names)}")
    state_rows, output_rows = _state_output_rows(model)

    # the value reference of each variable is its position
    vs: list[Variable] = [Variable("time", "s", "simulation time", 0, "time", "independent", "continuous", None, 0)]
    for i, s in enumerate(model.states):
        causality = "output" if state_rows[i] >= 0 else "local"
        vs.append(Variable(s.name, s.unit, s.description, len(vs), "state", causality, "continuous", float(xs[i]), i))
    known_units = tuple(dict.fromkeys(s.unit for s in (*model.states, *model.inputs, *model.outputs,
                                                         *model.parameters) if s.unit))
    for i, s in enumerate(model.states):
        vs.append(Variable(f"der({s.name})", derivative_unit(s.unit, known_units), f"time derivative of {s.name}",
                           len(vs), "derivative", "local", "continuous", None, i))
    for i, s in enumerate(model.inputs):
        vs.append(Variable(s.name, s.unit, s.description, len(vs), "input", "input", "continuous", float(us[i]), i))
    for j in output_rows:
        s = model.outputs[j]
        vs.append(Variable(s.name, s.unit, s.description, len(vs), "output", "output", "continuous", None, j))
    for k, spec in enumerate(model.parameter_specs):
        variability = "tunable" if spec.name in tunable_set else "fixed"
        vs.append(Variable(spec.name, spec.unit, spec.description, len(vs), "parameter", "parameter", variability,
                           float(model.p0[k]), k, float(spec.low), float(spec.high), bool(spec.low_open)))
    return FMULayout(ident, tuple(vs), tuple(state_rows), tuple(output_rows))
