"""Property-based tests (hypothesis): mutated parameter and settings files and CSV tables -- wrong types,
extreme magnitudes, removed and duplicated keys, huge integers, non-finite cells -- are either accepted
or refused with the toolkit's own error; never a traceback, never a hang."""

from __future__ import annotations

import json
import math
import sys
from importlib import resources

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controller.mpc.controller import MpcController
from controller.settings import default_settings_dict, load_settings
from htauv_cli.main import main
from plant import HtauvError
from plant.hydro.fit import fit_hydro, read_hydro_table
from plant.input_table import read_input_table

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

EXAMPLES = 100
"""Examples per property (derandomised: the same files on every run)."""
DEADLINE_MS = 20_000
"""A single example taking longer than this counts as a hang."""

FUZZ = settings(max_examples=EXAMPLES, deadline=DEADLINE_MS, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

ODD_VALUES = st.sampled_from([
    10 ** 400, -(10 ** 400), 10 ** 20, 0, -1, 1e308, -1e308, 5e-324, 1e-300, -0.0, math.nan, math.inf, -math.inf,
    True, False, "text", "", "1.0", [], [1.0], {}, {"a": 1}, 25.0, 1e6, -1e6, 0.5,
])


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def to_toml(data: dict, prefix: str = "") -> str:
    """A small TOML writer for the nested tables of the parameter and settings files (an empty table is
    written inline, ``key = {}``)."""
    scalars = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not (isinstance(v, dict) and v)]
    tables = {k: v for k, v in data.items() if isinstance(v, dict) and v}
    out = ([f"[{prefix}]"] if prefix and scalars else []) + scalars
    for key, table in tables.items():
        out.append(to_toml(table, f"{prefix}.{key}" if prefix else key))
    return "\n".join(out) + "\n"


def _paths(data: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for k, v in data.items():
        out.append((*prefix, k))
        if isinstance(v, dict):
            out += _paths(v, (*prefix, k))
    return out


@st.composite
def mutated(draw, base: dict) -> dict:
    """A copy of ``base`` with one to three keys changed, removed, renamed or added."""
    data = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["set", "remove", "rename", "add"]))
        if op == "set":
            parent[path[-1]] = draw(ODD_VALUES)
        elif op == "remove":
            del parent[path[-1]]
        elif op == "rename":
            parent[path[-1] + "x"] = parent.pop(path[-1])
        else:
            parent["extra_key"] = draw(ODD_VALUES)
    return data


PRESET = tomllib.loads(resources.files("plant").joinpath("presets", "htauv.toml").read_text("utf-8"))
DEFAULT_SETTINGS = default_settings_dict()


@FUZZ
@given(data=mutated(PRESET))
def test_mutated_parameter_files_are_accepted_or_refused_by_name(tmp_path_factory, capsys, data):
    path = tmp_path_factory.mktemp("fuzz_params") / "params.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    status = main(["trim", "--params", str(path), "--glide-angle", "25", "--piston", "0.05"])
    err = capsys.readouterr().err
    assert status in (0, 2), err
    assert "Traceback" not in err and err.count("\n") <= 1
    if status == 2:
        assert err.startswith("htauv trim: error: ")


@FUZZ
@given(data=mutated(DEFAULT_SETTINGS))
def test_mutated_settings_files_are_accepted_or_refused_by_name(tmp_path_factory, htauv_model, data):
    path = tmp_path_factory.mktemp("fuzz_settings") / "settings.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    try:
        MpcController(htauv_model, load_settings(path))
    except HtauvError as exc:
        assert isinstance(exc, ValueError) and str(exc)


CELL = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 30, 10 ** 30),
                 st.sampled_from(["", "x", "1e999", "-", " 1 ", "0x10", "1,5", '"q"', "nan", "inf", "1e-400"]))


@st.composite
def table_bytes(draw, columns: list[str]) -> bytes:
    header = [draw(st.sampled_from([c, c.upper(), f"{c} [rad]", f"{c} (deg)", f"{c} [m/s]", f"{c} [x]", c + "2"]))
              for c in columns]
    if draw(st.booleans()):
        header = header[:-1]
    rows = draw(st.lists(st.lists(CELL, min_size=len(columns) - 1, max_size=len(columns) + 1), max_size=12))
    newline = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    text = newline.join([",".join(header), *(",".join(str(c) for c in r) for r in rows)]) + newline
    raw = text.encode("utf-8")
    prefix = draw(st.sampled_from([b"", b"\xef\xbb\xbf", b"\xff\xfe", b"\x00"]))
    return prefix + raw


@FUZZ
@given(raw=table_bytes(["t", "delta_cmd", "piston_speed_cmd"]))
def test_mutated_input_tables_are_read_or_refused(tmp_path_factory, htauv_model, raw):
    path = tmp_path_factory.mktemp("fuzz_inputs") / "inputs.csv"
    path.write_bytes(raw)
    try:
        read_input_table(path, htauv_model)
    except HtauvError as exc:
        assert isinstance(exc, ValueError) and str(exc)


@FUZZ
@given(raw=table_bytes(["V", "alpha", "delta", "L", "D", "M"]))
def test_mutated_hydro_tables_are_fitted_or_refused(tmp_path_factory, raw):
    path = tmp_path_factory.mktemp("fuzz_tables") / "table.csv"
    path.write_bytes(raw)
    try:
        fit = fit_hydro(read_hydro_table(path), munk="keep")
    except HtauvError as exc:
        assert isinstance(exc, ValueError) and str(exc)
    else:
        assert all(math.isfinite(v) for v in fit.coefficients.values())


def test_the_writer_round_trips_the_presets():
    assert tomllib.loads(to_toml(PRESET)) == PRESET
    assert tomllib.loads(to_toml(DEFAULT_SETTINGS)) == DEFAULT_SETTINGS

