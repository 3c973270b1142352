"""Every value a campaign's runs can draw checked before the first run: a plant the runs cannot fly is refused.

A quantity's range (:mod:`controller.campaign.distributions`) holds one parameter at a time; the
parameter set has rules that tie several together (a stroke that contains 0, a stall angle beyond the
fitted range, ...), a water column that must stay physical over the mission's depths, and values of
no vehicle's magnitude (beyond :data:`plant.trim.scale.MAGNITUDE_LIMIT`). :func:`check_support` evaluates
them where the drawn values can reach: every parameter quantity at each of its
:meth:`~controller.campaign.distributions.Distribution.extremes` with the others at their medians,
then every pair of them at the corners of their extremes, and every corner of all of them when there
are at most :data:`MAX_JOINT_QUANTITIES`. The rules are linear in each parameter (orderings, sums; the
water column's density and volume in each of its parameters), so a rule that holds at the corners
holds between them: single and pairwise corners are exact for the rules of one or two parameters.
:func:`check_known` builds the mission's trims on the controllers' model with the values of the
quantities known to it at their medians.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

from controller.campaign.quantities import Quantity
from controller.kinds import controller_kind
from controller.missions.plan import MissionPlan
from controller.missions.plan_flight import PlanMission
from controller.modes.sawtooth import SawtoothMission
from plant.errors import ParameterError, TrimError
from plant.model import GliderModel
from plant.params import Params, parameter_specs, with_values
from plant.trim.scale import MAGNITUDE_LIMIT
from plant.water import check_water_column

if TYPE_CHECKING:
    from controller.campaign.spec import ControllerSpec

MAX_JOINT_QUANTITIES = 6
"""Up to this many varying parameters, every corner of their extremes is checked (2^6 = 64 sets)."""

_WATER = ("environment.", "body.compressibility", "body.thermal_expansion")
"""Names (prefixes) of the parameters the water column depends on."""


def _reference(quantities: Sequence[Quantity]) -> dict[str, float]:
    """Each parameter quantity's median draw (a fixed value as it is, a grid's first value)."""
    out = {}
    for q in quantities:
        d = q.distribution
        out[q.name] = d.values[0] if d.kind == "grid" else (d.a if d.kind == "fixed" else float(d.ppf(0.5)))
    return out


def _check_point(params: Params, values: Mapping[str, float], point: Mapping[str, float], bottom: float,
                 reach: str) -> None:
    """``params`` (whose values by name are ``values``) with ``point``'s values: the cross-field rules, then
    the water column down to ``bottom``."""
    changed = with_values(params, point)
    if any(name.startswith(_WATER) for name in point):
        check_water_column({**values, **point}, len(changed.environment.density_table), bottom, reach)


def _what(q: Quantity, value: float) -> str:
    unit = f" {q.unit}" if q.unit not in ("", "-") else ""
    if q.distribution.kind == "fixed":
        return f"The '{q.key}' value {value:g}{unit}"
    return f"The '{q.key}' {q.distribution.describe()} distribution, which reaches {value:g}{unit},"


def _magnitude(q: Quantity, value: float) -> None:
    """Refuse a value beyond :data:`MAGNITUDE_LIMIT` (a tiny one is as good as 0: an open range's end
    is approached by draws, and a density's range keeps it away from 0)."""
    if abs(value) > MAGNITUDE_LIMIT:
        raise ParameterError(f"{_what(q, value)} is of a magnitude no vehicle has (beyond {MAGNITUDE_LIMIT:g} "
                             "in SI units): every run reaching it would fail")


def _refusal(named: Sequence[tuple[Quantity, float]], exc: ParameterError) -> ParameterError:
    """The error of a set of values the runs can draw (the quantities that moved, and their values)."""
    if len(named) == 1:
        return ParameterError(f"{_what(*named[0])} makes the parameter set invalid: {exc}")
    values = ", ".join(f"'{q.key}' = {v:g}" for q, v in named)
    return ParameterError(f"The values {values} (together, as runs can draw them) make the parameter set "
                          f"invalid: {exc}")


def check_support(params: Params, quantities: Sequence[Quantity], bottom: float, reach: str) -> None:
    """Refuse the campaign if a value its runs can draw makes the plant's parameter set invalid or unphysical.

    Parameters
    ----------
    params : Params
        The base parameter set.
    quantities : sequence of Quantity
        The campaign's quantities (faults are skipped: they are no parameters).
    bottom : float
        The deepest depth of the mission (m): the water column must be physical down to it.
    reach : str
        What reaches ``bottom``, for the message (``"the mission ('mission.deep_depth' 6 m)"``).

    Raises
    ------
    ParameterError
        Naming the quantities' keys, the values they reach and why the set is invalid there.
    """
    own = [q for q in quantities if q.is_parameter]
    if not own:
        return
    nominal = {s.name: s.value for s in parameter_specs(params)}
    reference = _reference(own)
    varying = [q for q in own if q.varies]
    extremes = {q.name: sorted(set(q.distribution.extremes())) for q in own}
    for q in own:
        for value in extremes[q.name]:
            _magnitude(q, value)

    def blame(blamed: Sequence[Quantity], point: Mapping[str, float], exc: ParameterError) -> ParameterError:
        for q in blamed:  # a value invalid on its own is named alone
            try:
                _check_point(params, nominal, {q.name: point[q.name]}, bottom, reach)
            except ParameterError as alone:
                return _refusal([(q, point[q.name])], alone)
        return _refusal([(q, point[q.name]) for q in blamed], exc)

    try:
        _check_point(params, nominal, reference, bottom, reach)
        at_reference = with_values(params, reference)
    except ParameterError as exc:
        raise blame(own, reference, exc) from None
    values = {**nominal, **reference}

    def check(moved: Sequence[Quantity], corner: Sequence[float]) -> None:
        point = dict(zip((q.name for q in moved), corner))
        try:
            _check_point(at_reference, values, point, bottom, reach)
        except ParameterError as exc:
            raise blame(moved, {**reference, **point}, exc) from None

    for q in varying:
        for value in extremes[q.name]:
            check([q], [value])
    for a, b in itertools.combinations(varying, 2):
        for pair in itertools.product(extremes[a.name], extremes[b.name]):
            check([a, b], pair)
    if 2 < len(varying) <= MAX_JOINT_QUANTITIES:
        for corner in itertools.product(*(extremes[q.name] for q in varying)):
            check(varying, corner)


def check_known(params: Params, quantities: Sequence[Quantity], build: Callable[[Params], None]) -> None:
    """Refuse the campaign if the controllers' model, with the values of the quantities known to it at their
    medians (fixed ones as they are), cannot build the mission (its phases' trims).

    A design that cannot fly the mission towards an end of a distribution is a result of the campaign (its
    runs there are rows with status ``error``); one whose median draw cannot is a campaign of errors.

    Parameters
    ----------
    params : Params
        The base parameter set.
    quantities : sequence of Quantity
        The campaign's quantities; only the parameters ``known_to_controller`` are checked.
    build : callable
        Builds every controller's mission on a parameter set; raises ParameterError or TrimError naming the
        controller.

    Raises
    ------
    ParameterError
        Naming the quantities' keys, their values and why the mission cannot be built there.
    """
    known = [q for q in quantities if q.is_parameter and q.known_to_controller]
    if not known:
        return
    reference = _reference(known)
    try:
        build(with_values(params, reference))
    except (ParameterError, TrimError) as exc:
        named = ", ".join(f"'{q.key}' = {reference[q.name]:g}" for q in known)
        raise ParameterError(f"With the values known to the controller ({named}) its model cannot fly the "
                             f"mission: {exc}") from None


def check_plan(plan: MissionPlan, params: Params, controllers: Sequence[ControllerSpec], root: str) -> None:
    """The plan must fly on the base model with every controller's settings (trims, legs that complete, the
    step limit), every controller's kind one that flies plans; errors name ``<root>.mission.plan``."""
    model = GliderModel(params)
    for c in controllers:
        controller_kind(c.kind, f"{root}.controllers.{c.name}.kind", plan=True)
        try:
            PlanMission(model, plan, c.settings)
        except (ParameterError, TrimError) as exc:
            raise ParameterError(f"'{root}.mission.plan' with controller '{c.name}': {exc}") from None


def build_missions(params: Params, controllers: Sequence[ControllerSpec], plan: MissionPlan | None) -> None:
    """Every controller's mission (its phases' trims) on ``params``; errors name the controller."""
    model = GliderModel(params)
    for c in controllers:
        try:
            if plan is not None:
                PlanMission(model, plan, c.settings)
            else:
                SawtoothMission(model, c.settings.mission)
        except (ParameterError, TrimError) as exc:
            raise type(exc)(f"controller '{c.name}': {exc}") from None
