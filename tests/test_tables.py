"""The one CSV reader and writer (plant.tables), as the input table and the hydro table use them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant.errors import DataError, ParameterError
from plant.hydro.fit import read_hydro_table
from plant.input_table import read_input_table
from plant.simulate import simulate
from plant.simulate.result import signal_columns
from plant.tables import UNITS, Column, read_table, write_columns_csv

COLUMNS = (Column("t", "s"), Column("angle", "rad"), Column("force", "N"))
HEADER = b"t,angle,force"


def write(tmp_path, data: bytes, name: str = "t.csv"):
    path = tmp_path / name
    path.write_bytes(data)
    return path


# --- encodings, line endings, comments ------------------------------------------------------------------

def test_bom_crlf_comments_and_blank_lines(tmp_path):
    data = (b"\xef\xbb\xbf# a comment before the header\r\n\r\n" + HEADER + b"\r\n0,0.1,1\r\n"
            b"# a comment between rows\r\n,,\r\n   \r\n1,0.2,2\r\n")
    table = read_table(write(tmp_path, data), COLUMNS)
    np.testing.assert_array_equal(table["angle"], [0.1, 0.2])  # by construction: parsed decimals, as Python's
    np.testing.assert_array_equal(table.lines, [4, 8])
    assert len(table) == 2 and "force" in table and "t" in table


def test_lf_and_crlf_read_the_same(tmp_path):
    text = HEADER + b"\n0,0.1,1\n1,0.2,2\n"
    lf = read_table(write(tmp_path, text, "lf.csv"), COLUMNS)
    crlf = read_table(write(tmp_path, text.replace(b"\n", b"\r\n"), "crlf.csv"), COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(lf[c.name], crlf[c.name])  # the same decimals parsed


@pytest.mark.parametrize("data, message", [
    (HEADER + b"\n0,0.1,1 \xe9\n", r"t\.csv: cannot read table: line 2 is not UTF-8 text \(byte 0xe9\); save"),
    ("t,angle,force\n0,0.1,1\n".encode("utf-16"), r"t\.csv: cannot read table: the file is UTF-16 text"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", (r"t\.csv: cannot read table: line 3 holds a NUL byte; expected "
                                              r"UTF-8 text, not binary data")),
    (HEADER + b"\n0,0.1,1\n1,0\x00.2,2\n", r"line 3 holds a NUL byte"),
    (HEADER + b"\n0,0.1,1\r1,0.2,2\n", r"line 2: carriage return inside a line; expected LF or CRLF"),
    (HEADER + b'\n0,"0.1,1\n', r"line 2: not valid CSV \(unexpected end of data\)"),
    (HEADER + b'\n0,"0.1"5,1\n', r"line 2: not valid CSV \(',' expected after '\"'\)"),
])
def test_text_that_is_not_a_utf8_csv_is_refused(tmp_path, data, message):
    with pytest.raises(DataError, match=message):
        read_table(write(tmp_path, data), COLUMNS)


def test_very_long_cell_is_refused_with_its_line(tmp_path):
    huge = HEADER + b"\n0,0.1,1\n1," + b"9" * 200_000 + b",2\n"
    with pytest.raises(DataError, match=r"t\.csv: line 3: not valid CSV \(field larger than field limit"):
        read_table(write(tmp_path, huge), COLUMNS)
    long = HEADER + b"\n0," + b"9" * 100_000 + b",1\n"
    with pytest.raises(DataError, match=r"line 2, column 'angle': value '9{40}\.\.\.' is not finite") as info:
        read_table(write(tmp_path, long), COLUMNS)
    assert len(str(info.value)) < 200  # the cell is quoted cut short


# --- header ---------------------------------------------------------------------------------------------

def test_header_is_matched_without_regard_to_case_in_both_tables(htauv_model, tmp_path):
    _, u = read_input_table(write(tmp_path, b"T,DELTA_CMD,Piston_Speed_Cmd\n0,0.1,0\n"), htauv_model)
    np.testing.assert_array_equal(u, [[0.1, 0.0, 0.0]])  # parsed decimals; no thrust_cmd column: thrusters off
    table = read_hydro_table(write(tmp_path, b"v,ALPHA,Delta,l,d,m\n1,0.1,0,30,7,-12\n", "h.csv"))
    assert table.M[0] == -12.0


def test_the_thrust_column_is_optional_and_read_when_given(htauv_model, tmp_path):
    _, u = read_input_table(write(tmp_path, b"t,delta_cmd,piston_speed_cmd,thrust_cmd [N]\n0,0.1,0,4.5\n"),
                            htauv_model)
    np.testing.assert_array_equal(u, [[0.1, 0.0, 4.5]])  # by construction: parsed decimals
    with pytest.raises(DataError, match="header lacks column"):
        read_input_table(write(tmp_path, b"t,delta_cmd,thrust_cmd\n0,0.1,4.5\n"), htauv_model)


def test_expected_columns_differing_in_case_only_are_a_programming_error(tmp_path):
    with pytest.raises(ParameterError, match=r"'columns' argument must have names that differ other than in "
                                             r"case\. Got V, v instead"):
        read_table(write(tmp_path, b"V\n1\n"), [Column("V", "m/s"), Column("v", "m/s")])


def test_optional_and_extra_columns(tmp_path):
    columns = (*COLUMNS, Column("note", required=False))
    path = write(tmp_path, HEADER + b",other\n0,0.1,1,x\n")
    table = read_table(path, columns, extra_columns=True)
    assert "note" not in table and list(table.columns) == ["t", "angle", "force"]
    with pytest.raises(DataError, match=r"line 1: the header must name only the columns t, angle, force, "
                                        r"note \(optional\); unknown \['other'\]"):
        read_table(path, columns)
    with_note = read_table(write(tmp_path, b"note,force,angle,t\n5,1,0.1,0\n", "n.csv"), columns)
    assert list(with_note.columns) == ["t", "angle", "force", "note"] and with_note["note"][0] == 5.0


def test_missing_file_names_what_it_is(tmp_path):
    with pytest.raises(DataError, match=r"u\.csv: no such input table"):
        read_table(tmp_path / "u.csv", COLUMNS, what="input table")
    with pytest.raises(DataError, match=r"e\.csv: empty input table; expected a header t, angle, force"):
        read_table(write(tmp_path, b"# nothing\n\n", "e.csv"), COLUMNS, what="input table")


# --- units ----------------------------------------------------------------------------------------------

def test_delta_cmd_in_degrees_is_converted_to_rad(htauv_model, tmp_path):
    path = write(tmp_path, b"t [min],delta_cmd [deg],piston_speed_cmd (mm/s)\n0,10,1\n0.5,-5,0\n")
    t, u = read_input_table(path, htauv_model)
    np.testing.assert_allclose(t, [0.0, 30.0])
    np.testing.assert_allclose(u[:, 0], np.radians([10.0, -5.0]), rtol=1e-15)
    np.testing.assert_allclose(u[:, 1], [1e-3, 0.0], rtol=1e-15)


@pytest.mark.parametrize("unit, si, factor", [
    ("N m", "N m", 1.0), ("N*m", "N m", 1.0), ("N.m", "N m", 1.0), ("Nm", "N m", 1.0), ("N·m", "N m", 1.0),
    ("kN  m", "N m", 1e3), ("kN*m", "N m", 1e3), ("m s^-1", "m/s", 1.0), ("km/h", "m/s", 1 / 3.6),
    ("mm", "m", 1e-3), ("cm", "m", 1e-2), ("kN", "N", 1e3), ("deg/s", "rad/s", math.pi / 180),
    ("-", "", 1.0),
])
def test_unit_spellings_and_conversions(tmp_path, unit, si, factor):
    path = write(tmp_path, f"x [{unit}]\n2.5\n".encode())
    assert read_table(path, [Column("x", si)])["x"][0] == pytest.approx(2.5 * factor, rel=1e-15)
    if unit != si:
        assert UNITS[" ".join(unit.split())] == (si, pytest.approx(factor, rel=1e-15))


@pytest.mark.parametrize("header, message", [
    (b"t,delta_cmd [grad],piston_speed_cmd", (r"u\.csv: line 1: column 'delta_cmd \[grad\]' has unit 'grad'; it "
                                              r"cannot be converted to the SI unit 'rad' of column 'delta_cmd': "
                                              r"write 'delta_cmd \[rad\]' or one of: deg, °")),
    (b"t (s),delta_cmd,piston_speed_cmd [rad/s]", (r"column 'piston_speed_cmd \[rad/s\]' has unit 'rad/s'; it "
                                                   r"cannot be converted to the SI unit 'm/s'")),
    (b"t [kg],delta_cmd,piston_speed_cmd", (r"column 't \[kg\]' has unit 'kg'.*write 't \[s\]' or one of: ms, "
                                            r"min, h")),
])
def test_unknown_unit_is_refused(htauv_model, tmp_path, header, message):
    path = write(tmp_path, header + b"\n0,0,0\n", "u.csv")
    with pytest.raises(DataError, match=message):
        read_input_table(path, htauv_model)


def test_unit_of_a_dimensionless_column(tmp_path):
    with pytest.raises(DataError, match=r"has unit 'm'; it cannot be converted to the SI unit '' "
                                        r"\(dimensionless\) of column 'ratio': write 'ratio \[-\]' or one of: -, 1"):
        read_table(write(tmp_path, b"ratio [m]\n1\n"), [Column("ratio")])


def test_conversion_to_a_non_finite_value_is_refused(tmp_path):
    with pytest.raises(DataError, match=r"line 2, column 'x': value '1e306' is not finite"):
        read_table(write(tmp_path, b"x [km]\n1e306\n"), [Column("x", "m")])


# --- the writer -----------------------------------------------------------------------------------------

def test_written_table_reads_back_exactly(tmp_path):
    rng = np.random.default_rng(0)
    values = {"t": np.cumsum(rng.random(20)), "angle": rng.normal(size=20), "ratio": rng.normal(size=20) * 1e-300}
    columns = [("t", "s"), ("angle", "rad"), ("ratio", "")]
    path = write_columns_csv(tmp_path / "sub" / "w.csv", columns, values.__getitem__, comment="first\n\nthird")
    text = path.read_bytes()
    assert text.startswith(b"# first\n#\n# third\nt [s],angle [rad],ratio [-]\n") and b"\r" not in text
    back = read_table(path, [Column(name, unit) for name, unit in columns])
    for name, _ in columns:
        np.testing.assert_array_equal(back[name], values[name])  # by construction: repr round-trips a float
    assert back.lines[0] == 5


def test_simulation_csv_reads_back_through_the_reader(htauv_model, tmp_path):
    x0 = np.zeros(htauv_model.nx)
    x0[htauv_model.state_index("z")] = 10.0
    x0[htauv_model.state_index("v1")] = 0.1
    res = simulate(htauv_model, x0, np.linspace(0.0, 2.0, 3), np.zeros(htauv_model.nu))
    columns = signal_columns(htauv_model)
    back = read_table(res.to_csv(tmp_path / "run.csv"), [Column(n, u) for n, u in columns])
    for name, _ in columns:
        np.testing.assert_array_equal(back[name], res[name])  # by construction: repr round-trips a float
