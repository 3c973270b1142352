"""The campaign file: what to run, with which controllers, over which uncertain quantities.

A campaign file is TOML in SI units (angles in rad)::

    name = "robustness"
    params = "htauv"          # base parameter set: a preset or a file (relative to this file)
    settings = "mpc.toml"     # optional base settings (keys of controller/presets/mpc.toml)
    runs = 200                # sampled cases; every controller flies each case
    seed = 1                  # master seed: the plan and every run's noise derive from it
    sampling = "lhs"          # "random", "lhs" (Latin hypercube), "sobol", or "grid" (full factorial)

    [plant]
    integrator = "cvodes"     # or "rk4" with rk4_step = 0.005 (s, dividing the sample time) and
                              # compiled = true (the step in machine code: as accurate, faster)

    [mission]                 # kind "sawtooth": any key of the settings' [mission]
    cycles = 1
    # or: kind = "plan", plan = "survey.toml" (a mission plan, relative to this file, flown by
    # "mpc" and "pid" controllers; the settings' [mission] keys set its glides' piston and lead time)

    [controllers.MPC]         # name = the key; kind "mpc", "pid" or "no_elevator"
    kind = "mpc"
    mpc = {horizon = 30}      # settings overrides: tables [mpc], [estimator]

    [controllers."MPC as C"]  # a kind that flies a file: kind "fmu" (registered by fmu.controller) and
    kind = "fmu"              # the controller FMU (relative to this file), checked against the
    file = "mpc.fmu"          # parameter set and the controller's settings before any run

    [uncertain.hydrodynamics] # plant parameters by name (controller.campaign.quantities)
    KM = {distribution = "uniform", relative = 0.2}

    [faults]                  # faults and disturbances
    dropout = 0.02

    [report]
    depth_tolerance = 0.5     # m: a run succeeds if it completes within this of its depth envelope
    timeseries = [0, 1]       # run ids whose full time series are kept (DIR/timeseries/)

Every error names its key (``campaign.<key>``), what was expected and what was found, and comes
before any run: besides each key's own range, every value a run can draw is checked against the
parameter set's rules and the water column over the mission's depths
(:mod:`controller.campaign.support`), and what the campaign costs against the limits of
:mod:`controller.campaign.limits`.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from controller.campaign.files import check_baked, controller_file
from controller.campaign.limits import (
    MAX_CONTROLLERS,
    MAX_LHS_VALUES,
    MAX_RK4_STEPS_PER_SAMPLE,
    MAX_RUNS,
    MAX_TIMESERIES,
    check_missions,
)
from controller.campaign.quantities import Quantity, fault_quantities, parameter_quantities
from controller.campaign.support import build_missions, check_known, check_plan, check_support
from controller.missions.plan import MissionPlan, load_plan
from controller.reports.mission import csv_name
from controller.settings import Settings, load_settings
from plant.errors import ParameterError
from plant.params import PRESETS, Params, load_params, params_to_dict
from plant.toml_files import read_toml
from plant.validate import Field, Wording, check_keys, check_mapping, check_table, check_value

if TYPE_CHECKING:
    from controller.kinds import ControllerKind

ROOT = "campaign"
"""How the file's top level is named in messages."""

PLANS = ("random", "lhs", "sobol", "grid")
"""Sampling plans."""


MISSION_KINDS = ("sawtooth", "plan")
"""Mission kinds (``[mission] kind``): the settings' sawtooth, or a mission plan file (``plan = "..."``)."""


INTEGRATORS = ("cvodes", "rk4")
"""Plant integrators: variable-step CVODES (the default) or fixed-step RK4 of ``rk4_step``."""

CAMPAIGN_TIME_LIMIT = 1000.0
"""s: the OSQP time limit a campaign's MPC runs with unless its settings say otherwise (the largest
allowed): a solve that stops on a wall-clock limit would make a run depend on the machine's load."""

DEPTH_TOLERANCE = 0.5
"""m: default depth-envelope violation a successful run may have."""

WORDS = Wording(whole=True)
"""How a campaign file's messages name its keys: ``The 'campaign.runs' key must be a whole number in ...``."""

_TOP_KEYS = ("name", "params", "settings", "runs", "seed", "sampling", "plant", "mission", "controllers",
             "uncertain", "faults", "report")
_CONTROLLER_KEYS = ("kind", "settings", "mpc", "estimator", "file")
_STRING = Field("name", str)
_SAMPLING = Field("sampling", str, required=False, default="random", choices=PLANS)
_MISSION_KIND = Field("kind", str, required=False, default="sawtooth", choices=MISSION_KINDS)
_SEED = Field("seed", int, 0, 2 ** 63 - 1, required=False, default=0)
_PLANT = (Field("integrator", str, required=False, default="cvodes", choices=INTEGRATORS),
          Field("rk4_step", float, 0.0, low_open=True, unit="s", required=False),
          Field("compiled", bool, required=False, default=False))
_DEPTH_TOLERANCE = Field("depth_tolerance", float, 0.0, unit="m", required=False, default=DEPTH_TOLERANCE)
_REPORT_KEYS = ("depth_tolerance", "timeseries")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 _+.-]{0,63}$")

ROW_FORMAT = 1
"""Version of the row layout, part of the fingerprint: rows of another layout are never mixed."""


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of the comparison: its name (the rows' ``controller``), kind and settings.

    ``entry`` is the kind's registry entry, carried to the workers (a kind registered by a package above
    :mod:`controller` is then built in a process that never registered it); ``file`` and ``file_sha256``
    are the path and content hash of the file a kind that flies one flies.
    """

    name: str
    kind: str
    settings: Settings
    entry: ControllerKind | None = None
    file: str | None = None
    file_sha256: str | None = None


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign (see the module docstring); everything a task needs, files already read.

    Attributes
    ----------
    name, source : str
        Campaign name and the file it came from (as given; quoted in the replay commands).
    params : Params
        The base parameter set: the controllers' model and the plant's nominal values.
    mission_kind : str
    controllers : tuple of ControllerSpec
    plan : MissionPlan or None
        The mission plan of ``mission_kind = "plan"``.
    quantities : tuple of Quantity
        Fixed and sampled quantities, in file order (parameters, then faults).
    sampling : str
        One of :data:`PLANS`.
    runs : int
        Cases of the file's plan; a run id is a case, flown by every controller.
    seed : int
        Master seed.
    integrator : str
        One of :data:`INTEGRATORS`.
    rk4_step : float or None
        Internal RK4 step (s) with ``integrator = "rk4"``.
    compiled : bool
        With ``integrator = "rk4"``: the RK4 step compiled to machine code (a C compiler is needed;
        one compilation per worker process serves every run).
    depth_tolerance : float
        m: largest depth-envelope violation of a successful run.
    timeseries : tuple of int
        Run ids whose full time series are kept.
    """

    name: str
    source: str
    params: Params
    mission_kind: str
    controllers: tuple[ControllerSpec, ...]
    quantities: tuple[Quantity, ...]
    sampling: str
    runs: int
    seed: int
    integrator: str = "cvodes"
    rk4_step: float | None = None
    compiled: bool = False
    depth_tolerance: float = DEPTH_TOLERANCE
    plan: MissionPlan | None = None
    timeseries: tuple[int, ...] = field(default=())

    @property
    def integrator_label(self) -> str:
        """The plant's integrator in words, e.g. ``"rk4, step 0.005 s, compiled"``."""
        if self.rk4_step is None:
            return self.integrator
        return f"rk4, step {self.rk4_step:g} s" + (", compiled" if self.compiled else "")

    @property
    def controller_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.controllers)

    def controller(self, name: str) -> ControllerSpec:
        """The controller of that name; ParameterError listing the names if there is none."""
        for c in self.controllers:
            if c.name == name:
                return c
        raise ParameterError(f"the campaign has no controller '{name}'; it has: {', '.join(self.controller_names)}")

    @property
    def varying(self) -> tuple[Quantity, ...]:
        """The quantities whose value differs between runs."""
        return tuple(q for q in self.quantities if q.varies)

    def fingerprint(self) -> str:
        """A hash of everything that decides the rows (not the name, the report options or ``--runs``)."""
        data = {
            "format": ROW_FORMAT, "params": params_to_dict(self.params), "mission": self.mission_kind,
            "plan": repr(self.plan),
            "controllers": [[c.name, c.kind, repr(c.settings), *((c.file_sha256,) if c.file_sha256 else ())]
                            for c in self.controllers],
            "quantities": [[q.name, repr(q.distribution), q.known_to_controller] for q in self.quantities],
            "sampling": self.sampling, "runs": self.runs, "seed": self.seed, "integrator": self.integrator,
            "rk4_step": self.rk4_step,
        }
        if self.compiled:  # only then: the fingerprints of the other campaigns stay as they were
            data["compiled"] = True
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _string(value: Any, key: str) -> str:
    return str(check_value(_STRING, value, key, WORDS))


def _whole(value: Any, key: str, low: int, high: int) -> int:
    return int(check_value(Field(key.rpartition(".")[2], int, low, high), value, key, WORDS))


def _resolve(name: str, base_dir: Path, presets: tuple[str, ...] = ()) -> str | Path:
    """A preset name as it is, a path relative to the campaign file's folder."""
    if name in presets:
        return name
    path = Path(name)
    return path if path.is_absolute() else base_dir / path


def _file(value: Any, key: str, base_dir: Path, presets: tuple[str, ...] = ()) -> str | Path:
    """The preset or file a key names, which must exist; ParameterError naming the key otherwise."""
    found = _resolve(_string(value, key), base_dir, presets)
    if isinstance(found, Path) and not found.is_file():
        what = f"a preset ({', '.join(presets)}) or a file" if presets else "a file"
        raise ParameterError(f"The '{key}' key must name {what}. Got '{found}', which does not exist.")
    return found


def _in_table(key: str, exc: ParameterError) -> ParameterError:
    """A settings error of the campaign table ``key``, its settings keys named as campaign keys.

    Without a settings file every value came from the campaign file: ``'mpc.horizon'`` becomes
    ``'campaign.controllers.<name>.mpc.horizon'`` and ``'mission.cycles'`` ``'campaign.mission.cycles'``.
    With one, the message keeps the file's own keys and names the file.
    """
    text = str(exc)
    if text.startswith("settings: "):
        text = text.removeprefix("settings: ")
        text = re.sub(r"'((?:mpc|estimator)\.[^']*)'", lambda m: f"'{key}.{m.group(1)}'", text)
        text = re.sub(r"'(mission\.[^']*)'", lambda m: f"'{ROOT}.{m.group(1)}'", text)
        return ParameterError(text)
    return ParameterError(f"in '{key}': {text}")


def _controllers(table: Any, base_settings: str | Path | None, mission: dict[str, Any],
                 base_dir: Path, params: Params) -> tuple[ControllerSpec, ...]:
    from controller.kinds import CONTROLLER_KINDS, controller_kind

    where = f"{ROOT}.controllers"
    body = check_mapping(table, where)
    if not body:
        raise ParameterError(f"The '{where}' table must name at least one controller (kinds: "
                             f"{', '.join(CONTROLLER_KINDS)}).")
    if len(body) > MAX_CONTROLLERS:
        raise ParameterError(f"The '{where}' table may name at most {MAX_CONTROLLERS} controllers (each is built "
                             f"before the first run). Got {len(body)} instead.")
    out = []
    files: dict[str, str] = {}  # each replay time-series file, by the controller that writes it
    for name, entry in body.items():
        key = f"{where}.{name}"
        if not _NAME.match(str(name)):
            raise ParameterError(f"The controller name '{key}' must be letters, digits, spaces and _ - + . "
                                 f"(it names files). Got {name!r} instead.")
        entry = check_mapping(entry, key)
        check_keys(entry, _CONTROLLER_KEYS, key, WORDS)
        kind = controller_kind(entry.get("kind"), f"{key}.kind")
        file = csv_name(str(name))
        if file in files:
            raise ParameterError(f"The controller names '{where}.{files[file]}' and '{key}' both write the "
                                 f"time series '{file}'; give names that differ in more than case, spaces, "
                                 "'-' and '_'")
        files[file] = str(name)
        path = _file(entry["settings"], f"{key}.settings", base_dir) if "settings" in entry else base_settings
        mpc = dict(check_mapping(entry.get("mpc", {}), f"{key}.mpc"))
        osqp = dict(check_mapping(mpc.get("osqp", {}), f"{key}.mpc.osqp"))
        mpc["osqp"] = {"time_limit": CAMPAIGN_TIME_LIMIT, **osqp}
        estimator = check_mapping(entry.get("estimator", {}), f"{key}.estimator")
        try:
            settings = load_settings(path, mission=mission, mpc=mpc, estimator=estimator)
        except ParameterError as exc:
            raise _in_table(key, exc) from None
        path = _file(entry["file"], f"{key}.file", base_dir) if "file" in entry else None
        path, digest = controller_file(kind, key, path, params, settings)
        out.append(ControllerSpec(str(name), kind.name, settings, kind, path, digest))
    return tuple(out)


def _depth_reach(controllers: tuple[ControllerSpec, ...], plan: MissionPlan | None) -> tuple[float, str]:
    """The deepest depth of the mission (m) and what reaches it, for the water column's check."""
    if plan is not None:
        return plan.envelope[1], f"the plan's envelope ('envelope.bottom' {plan.envelope[1]:g} m)"
    deep = max(c.settings.mission.deep_depth for c in controllers)
    return deep, f"the mission ('{ROOT}.mission.deep_depth' {deep:g} m)"


def _plan(data: Mapping[str, Any], quantities: list[Quantity]) -> tuple[str, int]:
    sampling = check_value(_SAMPLING, data.get("sampling", _SAMPLING.default), f"{ROOT}.sampling", WORDS)
    grids = [q for q in quantities if q.distribution.kind == "grid"]
    drawn = [q for q in quantities if q.distribution.sampled]
    if sampling == "grid":
        if drawn:
            raise ParameterError(f"The '{ROOT}.sampling' plan 'grid' takes grids only; '{drawn[0].key}' has a "
                                 f"{drawn[0].distribution.kind} distribution (use 'random', 'lhs' or 'sobol')")
        size = math.prod(len(q.distribution.values) for q in grids)
        if size > MAX_RUNS:
            raise ParameterError(f"The grid of {ROOT}.uncertain has {size} points; at most {MAX_RUNS} are allowed")
        runs = _whole(data["runs"], f"{ROOT}.runs", 1, size) if "runs" in data else size
        return sampling, runs
    if grids:
        raise ParameterError(f"The '{grids[0].key}' grid needs '{ROOT}.sampling = \"grid\"' (full factorial). "
                             f"Got '{sampling}' instead.")
    if "runs" not in data:
        raise ParameterError(f"missing key '{ROOT}.runs': the number of sampled cases")
    runs = _whole(data["runs"], f"{ROOT}.runs", 1, MAX_RUNS)
    if sampling == "lhs" and runs * len(drawn) > MAX_LHS_VALUES:
        raise ParameterError(f"The '{ROOT}.runs' key of a Latin hypercube of {len(drawn)} drawn quantities must be "
                             f"at most {MAX_LHS_VALUES // len(drawn)} (the plan's {MAX_LHS_VALUES} values at most, "
                             f"drawn at once). Got {runs} instead.")
    return sampling, runs



def _plant(table: Any, controllers: tuple[ControllerSpec, ...]) -> tuple[str, float | None, bool]:
    where = f"{ROOT}.plant"
    body = check_mapping(table, where)
    values = check_table(body, _PLANT, where, WORDS)
    integrator, step, compiled = values["integrator"], values["rk4_step"], values["compiled"]
    if integrator == "cvodes":
        for key in ("rk4_step", "compiled"):
            if key in body:
                raise ParameterError(f"The '{where}.{key}' key applies to integrator 'rk4'. Got 'cvodes'.")
        return integrator, None, False
    if "rk4_step" not in body:
        raise ParameterError(f"missing key '{where}.rk4_step': the RK4 step in seconds")
    for c in controllers:
        Ts = c.settings.mpc.sample_time
        if Ts / step > MAX_RK4_STEPS_PER_SAMPLE:
            raise ParameterError(f"The '{where}.rk4_step' key must be at least {Ts / MAX_RK4_STEPS_PER_SAMPLE:g} s: "
                                 f"a smaller step takes more than {MAX_RK4_STEPS_PER_SAMPLE} RK4 steps per sample "
                                 f"time {Ts:g} s of controller '{c.name}'. Got {body['rk4_step']!r} instead.")
        n = round(Ts / step)
        if n < 1 or abs(n * step - Ts) > 1e-9 * Ts:
            raise ParameterError(f"The '{where}.rk4_step' key must divide the sample time {Ts:g} s of controller "
                                 f"'{c.name}'. Got {body['rk4_step']!r} instead.")
    return integrator, step, compiled


def _report(table: Any) -> tuple[float, tuple[int, ...]]:
    where = f"{ROOT}.report"
    body = check_mapping(table, where)
    check_keys(body, _REPORT_KEYS, where, WORDS)
    tol = check_value(_DEPTH_TOLERANCE, body.get("depth_tolerance", DEPTH_TOLERANCE), f"{where}.depth_tolerance",
                      WORDS)
    series = body.get("timeseries", [])
    if not isinstance(series, list):
        raise ParameterError(f"The '{where}.timeseries' key must be a list of run ids. Got {series!r} instead.")
    if len(series) > MAX_TIMESERIES:
        raise ParameterError(f"The '{where}.timeseries' key may list at most {MAX_TIMESERIES} run ids (a run's time "
                             f"series is megabytes). Got {len(series)} instead.")
    ids = tuple(_whole(v, f"{where}.timeseries", 0, MAX_RUNS - 1) for v in series)
    return tol, ids


def campaign_from_dict(data: Mapping[str, Any], source: str = "<dict>", base_dir: str | Path = ".") -> CampaignSpec:
    """Validate a parsed campaign file; paths in it are relative to ``base_dir``.

    Raises
    ------
    ParameterError
        Naming the key (``campaign.<key>``), what was expected and what was found.
    """
    try:
        base = Path(base_dir)
        body = check_mapping(data, ROOT)
        check_keys(body, _TOP_KEYS, ROOT, WORDS)
        name = _string(body.get("name", Path(source).stem or "campaign"), f"{ROOT}.name")
        params = load_params(_file(body.get("params", "htauv"), f"{ROOT}.params", base, PRESETS))
        settings = _file(body["settings"], f"{ROOT}.settings", base) if "settings" in body else None
        mission = dict(check_mapping(body.get("mission", {}), f"{ROOT}.mission"))
        kind = check_value(_MISSION_KIND, mission.pop("kind", _MISSION_KIND.default), f"{ROOT}.mission.kind", WORDS)
        plan = None
        if kind == "plan":
            if "plan" not in mission:
                raise ParameterError(f"missing key '{ROOT}.mission.plan': the mission plan file of kind 'plan'")
            plan = load_plan(_file(mission.pop("plan"), f"{ROOT}.mission.plan", base))
        elif "plan" in mission:
            raise ParameterError(f"The '{ROOT}.mission.plan' key applies to kind 'plan'; this mission is a "
                                 f"{kind}")
        try:
            load_settings(settings, mission=mission)
        except ParameterError as exc:
            raise _in_table(f"{ROOT}.mission", exc) from None
        if "controllers" not in body:
            raise ParameterError(f"missing key '{ROOT}.controllers': the controllers to compare")
        controllers = _controllers(body["controllers"], settings, mission, base, params)
        if plan is not None:
            check_plan(plan, params, controllers, ROOT)
        quantities = parameter_quantities(body.get("uncertain", {}), params, f"{ROOT}.uncertain")
        check_baked(controllers, quantities, f"{ROOT}.controllers")
        check_support(params, quantities, *_depth_reach(controllers, plan))
        check_known(params, quantities, lambda changed: build_missions(changed, controllers, plan))
        quantities += fault_quantities(body.get("faults", {}), params, f"{ROOT}.faults")
        sampling, runs = _plan(body, quantities)
        check_missions(runs, len(controllers), f"The '{ROOT}.runs' key")
        seed = check_value(_SEED, body.get("seed", _SEED.default), f"{ROOT}.seed", WORDS)
        integrator, rk4_step, compiled = _plant(body.get("plant", {}), controllers)
        tol, series = _report(body.get("report", {}))
        return CampaignSpec(name=name, source=source, params=params, mission_kind=kind, controllers=controllers,
                            quantities=tuple(quantities), sampling=sampling, runs=runs, seed=seed,
                            integrator=integrator, rk4_step=rk4_step, compiled=compiled, depth_tolerance=tol,
                            timeseries=series, plan=plan)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def load_campaign(path: str | Path) -> CampaignSpec:
    """Load and validate a campaign file (see the module docstring).

    Raises
    ------
    ParameterError
        If the file is missing, unreadable or not TOML, or any key is unknown or any value invalid.
    """
    data = read_toml(path, "campaign file")
    return campaign_from_dict(data, str(path), Path(path).parent)
