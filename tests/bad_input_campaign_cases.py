"""Campaign files and flags refused before the first run, for ``tests/test_bad_input.py``: every key of a
campaign file with a value of every wrong TOML type (and out-of-range values of the right one), the
values a run can draw that make the parameter set invalid or unphysical, unbounded counts, replay
destinations and controller names whose files collide. Each case is a command line and a text its one
line must contain (the key or flag); ``CAMPAIGN_FILES`` are written into the ``{files}`` folder.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Mapping
from typing import Any

from bad_input_files import CAMPAIGN

from plant.toml_files import tomllib

__all__ = ["CAMPAIGN_CASES", "CAMPAIGN_FILES", "toml_text"]

CAMPAIGN_CASES: list[tuple[list[str], str]] = []
CAMPAIGN_FILES: dict[str, str | bytes] = {}
OUT = ["--out", "{out}/campaign"]


def _value(value: Any) -> str:
    """A TOML value (inline form)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else repr(value))
    if isinstance(value, (int, datetime.datetime)):
        return value.isoformat() if isinstance(value, datetime.datetime) else str(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else f'"{key}"'


def toml_text(data: Mapping[str, Any]) -> str:
    """A TOML document of ``data``: plain values first, then each table as ``[a.b]`` (recursively)."""
    lines: list[str] = []

    def emit(table: Mapping[str, Any], path: list[str]) -> None:
        if path:
            lines.append(f"[{'.'.join(_key(p) for p in path)}]")
        for k, v in table.items():
            if not isinstance(v, Mapping):
                lines.append(f"{_key(k)} = {_value(v)}")
        for k, v in table.items():
            if isinstance(v, Mapping):
                emit(v, [*path, k])

    emit(data, [])
    return "\n".join(lines) + "\n"


BASE = tomllib.loads(CAMPAIGN)
"""The corpus's good campaign as a mapping (runs, sampling, mission, controllers, uncertain, faults)."""


def _with(path: tuple[str, ...], value: Any) -> dict[str, Any]:
    """``BASE`` with the key at ``path`` set to ``value`` (tables on the way created)."""
    data = tomllib.loads(CAMPAIGN)
    table = data
    for part in path[:-1]:
        table = table.setdefault(part, {})
    table[path[-1]] = value
    return data


def file_case(name: str, data: Mapping[str, Any], expected: str, flags: tuple[str, ...] = ()) -> None:
    CAMPAIGN_FILES[name] = toml_text(data)
    CAMPAIGN_CASES.append((["campaign", f"{{files}}/{name}", *flags, *OUT], expected))


WHEN = datetime.datetime(1979, 5, 27, 7, 32)
TYPES: dict[str, Any] = {"string": "4", "integer": 7, "float": 2.5, "bool": True, "array": [1, 2],
                         "table": {"a": 1}, "datetime": WHEN}
"""A value of every TOML type."""

KEYS: dict[tuple[str, ...], tuple[set[str], list[Any]]] = {
    # key path: (the types it accepts, values of an accepted type it still refuses)
    ("name",): ({"string"}, [""]),
    ("params",): ({"string"}, ["", "no_such_set"]),
    ("settings",): ({"string"}, ["", "no_such_settings.toml"]),
    ("runs",): ({"integer"}, [0, -4, 10_000_001, 10 ** 400]),
    ("seed",): ({"integer"}, [-1, 2 ** 63, 10 ** 400]),
    ("sampling",): ({"string"}, ["", "halton"]),
    ("plant",): ({"table"}, []),
    ("plant", "integrator"): ({"string"}, ["", "euler"]),
    ("plant", "compiled"): ({"bool"}, []),
    ("mission",): ({"table"}, []),
    ("mission", "kind"): ({"string"}, ["", "lawnmower"]),
    ("mission", "cycles"): ({"integer"}, [0, -1, 10 ** 400]),
    ("mission", "glide_angle"): ({"integer", "float"}, [0.0, 25.0, math.nan, math.inf]),
    ("mission", "deep_depth"): ({"integer", "float"}, [-5.0, 1e300, math.nan]),
    ("mission", "max_duration"): ({"integer", "float"}, [0.0, 2e6, math.inf]),
    ("mission", "surface_depth"): ({"integer", "float"}, [-10.0]),
    ("controllers",): ({"table"}, [{}]),
    ("controllers", "MPC"): ({"table"}, []),
    ("controllers", "MPC", "kind"): ({"string"}, ["", "lqr"]),
    ("controllers", "MPC", "settings"): ({"string"}, ["", "no_such_settings.toml"]),
    ("controllers", "MPC", "mpc"): ({"table"}, []),
    ("controllers", "MPC", "estimator"): ({"table"}, []),
    ("controllers", "MPC", "mpc", "horizon"): ({"integer"}, [0, 251, 10 ** 400]),
    ("controllers", "MPC", "mpc", "sample_time"): ({"integer", "float"}, [0.0, 1e-300, math.nan]),
    ("uncertain",): ({"table"}, []),
    ("uncertain", "hydrodynamics"): ({"table"}, []),
    ("uncertain", "hydrodynamics", "KM"): ({"integer", "float", "table"}, [math.nan, math.inf, {},
                                                                          {"distribution": "uniform"}]),
    ("uncertain", "hydrodynamics", "KM", "relative"): ({"integer", "float"}, [0.0, -0.2, 1e308, math.inf]),
    ("uncertain", "hydrodynamics", "KM", "distribution"): ({"string"}, ["", "gauss"]),
    ("faults",): ({"table"}, []),
    ("faults", "dropout"): ({"integer", "float", "table"}, [1.0, -0.1, math.nan]),
    ("faults", "noise_scale"): ({"integer", "float", "table"}, [-1.0, math.inf]),
    ("report",): ({"table"}, []),
    ("report", "depth_tolerance"): ({"integer", "float"}, [-0.5, math.nan]),
    ("report", "timeseries"): ({"array"}, [[-1], [10_000_000], ["0"], [0.5]]),
}
"""Every key a campaign file may hold (of this corpus' campaign), what it accepts and what it refuses."""


def _expected(path: tuple[str, ...]) -> str:
    """The key as its message names it (or a key below it: ``'campaign.uncertain.hydrodynamics.KM.low'``)."""
    return "'campaign." + ".".join(path)


for path, (accepted, refused) in KEYS.items():
    stem = "_".join(path)
    for type_name, value in TYPES.items():
        if type_name in accepted:
            continue
        file_case(f"ck_{stem}_{type_name}.toml", _with(path, value), _expected(path))
    for i, value in enumerate(refused):
        # a relative spread that overflows is named with the distribution it makes
        expected = "'relative' = 1e+308" if value == 1e308 else _expected(path)
        file_case(f"ck_{stem}_bad{i}.toml", _with(path, value), expected)


# -- the same parameter twice; values a run can draw that the parameter set or the water column refuses
TWICE = CAMPAIGN.replace("[uncertain.hydrodynamics]", '[uncertain]\n"hydrodynamics.KM" = -110.0\n'
                                                      "[uncertain.hydrodynamics]")
CAMPAIGN_FILES["cq_twice.toml"] = TWICE
for expected in ("'hydrodynamics.KM' is given twice", "'campaign.uncertain.\"hydrodynamics.KM\"'",
                 "'KM' in [campaign.uncertain.hydrodynamics]"):
    CAMPAIGN_CASES.append((["campaign", "{files}/cq_twice.toml", *OUT], expected))
for name, uncertain, expected in [
    ("cq_stroke.toml", {"piston": {"stroke_max": -0.01}},
     "The 'campaign.uncertain.piston.stroke_max' value -0.01 m makes the parameter set invalid"),
    ("cq_stroke_drawn.toml", {"piston": {"stroke_max": {"distribution": "uniform", "low": -0.01, "high": 0.06}}},
     "'campaign.uncertain.piston.stroke_max' uniform [-0.01, 0.06] distribution, which reaches -0.01 m"),
    ("cq_stall.toml", {"hydrodynamics": {"stall_angle": {"distribution": "uniform", "low": 0.05, "high": 0.1}}},
     "'campaign.uncertain.hydrodynamics.stall_angle' uniform [0.05, 0.1] distribution"),
    ("cq_stall_fixed.toml", {"hydrodynamics": {"stall_angle": 0.15}},
     "'hydrodynamics.fit_alpha_max' parameter must be at most 'hydrodynamics.stall_angle'"),
    # each alone is valid with the other's median, the two together at their near ends are not
    ("cq_fit_speeds.toml", {"hydrodynamics": {"fit_speed_min": {"distribution": "uniform", "low": 0.1, "high": 1.2},
                                              "fit_speed_max": {"distribution": "uniform", "low": 1.1, "high": 2.0}}},
     "'campaign.uncertain.hydrodynamics.fit_speed_min' = 1.2, 'campaign.uncertain.hydrodynamics.fit_speed_max' = 1.1"),
    ("cq_water_pair.toml", {"environment": {"density_gradient": {"distribution": "uniform", "low": -10.0, "high": 0.0},
                                            "rho": {"distribution": "uniform", "low": 50.0, "high": 1025.0}}},
     "The water column is not physical at"),
    ("cq_magnitude.toml", {"hydrodynamics": {"KM": -1e31}},
     "'campaign.uncertain.hydrodynamics.KM' value -1e+31 kg/rad is of a magnitude no vehicle has"),
    ("cq_magnitude_drawn.toml", {"hydrodynamics": {"KM": {"distribution": "uniform", "relative": 1e40}}},
     "'campaign.uncertain.hydrodynamics.KM' uniform"),
    ("cq_normal_overflow.toml", {"hydrodynamics": {"KM": {"distribution": "normal", "relative": 1e307}}},
     "'campaign.uncertain.hydrodynamics.KM' normal distribution overflows the float range"),
    ("cq_grid_overflow.toml", {"hydrodynamics": {"KM": {"distribution": "grid", "relative": [0.0, 1e307]}}},
     "'campaign.uncertain.hydrodynamics.KM.relative' values overflow the float range"),
]:
    file_case(name, {**BASE, "uncertain": uncertain}, expected)
file_case("cq_deep_gradient.toml", {**BASE, "mission": {"cycles": 1, "shallow_depth": 5.0, "deep_depth": 150.0},
                                    "uncertain": {"environment": {"density_gradient": -10.0}}},
          "over the depths 0 to 150 m of the mission ('campaign.mission.deep_depth' 150 m)")
file_case("cq_deep_compressible.toml", {**BASE, "mission": {"cycles": 1, "shallow_depth": 5.0, "deep_depth": 10000.0},
                                        "uncertain": {"body": {"compressibility": 1e-7}}},
          "The hull has no volume left at")

# -- what runs cost: the plant's RK4 step, the counts of runs and workers
file_case("cq_rk4_tiny.toml", {**BASE, "plant": {"integrator": "rk4", "rk4_step": 1e-9}},
          "The 'campaign.plant.rk4_step' key must be at least 5e-05 s")
RANDOM = {**BASE, "sampling": "random"}
file_case("cq_random.toml", RANDOM, "--runs 100000000000 exceeds the most runs of a campaign, 10000000",
          ("--runs", "100000000000"))
CAMPAIGN_CASES.append((["campaign", "{files}/cq_random.toml", "--runs", "10000001", *OUT],
                       "--runs 10000001 exceeds the most runs of a campaign"))
for flags in (["--workers", "100000"], ["--executor", "dask", "--workers", "100000"],
              ["--executor", "processes", "--workers", "1000000000000"]):
    CAMPAIGN_CASES.append((["campaign", "{files}/cq_random.toml", *flags, *OUT], "--workers must be at most"))

# -- replays: run ids, and the folder they write
for run_id in ("99999999999999999999", "10000000"):
    CAMPAIGN_CASES.append((["campaign", "{files}/cq_random.toml", "--replay", run_id, *OUT],
                           f"--replay must be below 10000000, the most runs of a campaign. Got {run_id}"))
CAMPAIGN_FILES["a_campaign/campaign.json"] = '{"name": "an earlier campaign"}\n'
CAMPAIGN_CASES.append((["campaign", "{files}/cq_random.toml", "--replay", "0", "--out", "{files}/a_campaign"],
                       "holds a campaign (campaign.json, runs/): a replay there would overwrite its summary.md"))

# -- controllers whose replay files collide
for name, controllers, expected in [
    ("cq_names_space.toml", {"A B": {"kind": "pid"}, "A_B": {"kind": "pid"}},
     "'campaign.controllers.A B' and 'campaign.controllers.A_B' both write the time series 'mission_a_b.csv'"),
    ("cq_names_case.toml", {"MPC": {"kind": "mpc"}, "mpc": {"kind": "pid"}},
     "'campaign.controllers.MPC' and 'campaign.controllers.mpc' both write the time series 'mission_mpc.csv'"),
    ("cq_names_dash.toml", {"no-elevator": {"kind": "no_elevator"}, "No_Elevator": {"kind": "no_elevator"}},
     "both write the time series 'mission_no_elevator.csv'"),
]:
    file_case(name, {**BASE, "controllers": controllers}, expected)

# -- where a campaign writes: a report name a folder takes, an --out below a link to nothing
CAMPAIGN_CASES.append((["campaign", "{files}/c_good.toml", "--out", "{out}/report_taken"],
                       "'{out}/report_taken/summary.md' is a folder; the report file 'summary.md' cannot be written"))
CAMPAIGN_CASES.append((["campaign", "{files}/c_good.toml", "--out", "{out}/dangling"],
                       "--out '{out}/dangling': '{out}/dangling' is a symbolic link to"))
CAMPAIGN_CASES.append((["campaign", "{files}/c_good.toml", "--out", "{out}/dangling/below"],
                       "is a symbolic link to"))

# -- what a campaign costs before its first run: controllers, missions, a Latin hypercube, kept time series
file_case("cq_controllers.toml", {**BASE, "controllers": {f"PID{i}": {"kind": "pid"} for i in range(17)}},
          "The 'campaign.controllers' table may name at most 16 controllers")
file_case("cq_lhs_values.toml", {**BASE, "runs": 10_000_000, "uncertain": {"hydrodynamics": {
    "KM": {"distribution": "uniform", "relative": 0.2}, "KL": {"distribution": "uniform", "relative": 0.2}}}},
          "The 'campaign.runs' key of a Latin hypercube of 2 drawn quantities must be at most 5000000")
THREE = {"MPC": {"kind": "mpc"}, "PID": {"kind": "pid"}, "NE": {"kind": "no_elevator"}}
file_case("cq_missions.toml", {**RANDOM, "runs": 10_000_000, "controllers": THREE},
          "The 'campaign.runs' key 10000000 with 3 controllers makes 30000000 missions; at most 20000000")
file_case("cq_three.toml", {**RANDOM, "controllers": THREE}, "--runs 8000000 with 3 controllers makes 24000000",
          ("--runs", "8000000"))
file_case("cq_timeseries_many.toml", {**RANDOM, "report": {"timeseries": list(range(101))}},
          "The 'campaign.report.timeseries' key may list at most 100 run ids")
CAMPAIGN_FILES["cq_timeseries.toml"] = toml_text({**BASE, "report": {"timeseries": [0]}})
CAMPAIGN_CASES.append((["campaign", "{files}/cq_timeseries.toml", "--out", "{out}/ts_taken"],
                       "'{out}/ts_taken/timeseries' is a file; the campaign's folder 'timeseries/' cannot be made"))

# -- values known to the controller: its model must trim the mission's phases at their medians
for name, table, expected in [
    ("cq_known_fixed.toml", {"distribution": "uniform", "low": 45.0, "high": 55.0, "known_to_controller": True},
     "With the values known to the controller ('campaign.uncertain.hydrodynamics.KD0' = 50) its model cannot fly"),
]:
    file_case(name, {**BASE, "uncertain": {"hydrodynamics": {"KD0": table}}}, expected)
file_case("cq_plan_missing.toml", {**BASE, "mission": {"kind": "plan", "plan": "no_such_plan.toml"}},
          "The 'campaign.mission.plan' key must name a file. Got")
