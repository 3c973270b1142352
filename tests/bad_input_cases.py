"""The corpus of bad command lines for ``tests/test_bad_input.py``: each case is a command line (with
``{files}`` and ``{out}`` placeholders) and a text its one-line error must contain (the offending flag,
key, column or path, or what was expected). The commands that fly missions (campaigns, mission plans,
co-simulation) have theirs in ``tests/bad_input_mission_cases.py``.

``FILES`` (``tests/bad_input_files.py``) are written once per session into the ``{files}`` folder.
``{out}`` is a folder that already holds a file the command must leave untouched.
"""

from __future__ import annotations

from bad_input_files import FILES

__all__ = ["CASES", "FILES"]

# ------------------------------------------------------------------------------------------ the cases
# (argv, expected text in the one stderr line); {files} and {out} are filled in by the test.
OUT = ["--out", "{out}"]

CASES: list[tuple[list[str], str]] = []


def case(argv: list[str], expected: str) -> None:
    CASES.append((argv, expected))


# -- every parameter-file defect through every command that loads one
PARAM_DEFECTS = {
    "p_huge_int.toml": "'hydrodynamics.KL0'",
    "p_unknown_key.toml": "unknown key 'hydrodynamics.KL2'",
    "p_missing_key.toml": "missing key 'hydrodynamics.KD0'",
    "p_string.toml": "'hydrodynamics.KL' parameter must be a number",
    "p_nan.toml": "'hydrodynamics.KL'",
    "p_inf.toml": "'hydrodynamics.KD0'",
    "p_negative_mass.toml": "'body.moving_mass'",
    "p_degrees.toml": "not degrees",
    "p_reversed_stroke.toml": "'piston.stroke_min' parameter must be below 'piston.stroke_max'",
    "p_positive_kq.toml": "'hydrodynamics.Kq'",
    "p_bool.toml": "'piston.max_speed'",
    "p_kind.toml": "'kind' key must be one of",
    "p_no_kind.toml": "'kind' key",
    "p_name_empty.toml": "'name' key",
    "p_section_scalar.toml": "'piston'",
    "p_not_toml.toml": "not valid TOML",
    "p_duplicate_key.toml": "not valid TOML",
    "p_binary.toml": "p_binary.toml",
    "p_latin1.toml": "p_latin1.toml",
    "p_array.toml": "'hydrodynamics.KL'",
    "p_radius.toml": "'piston.radius'",
    "p_stroke_no_zero.toml": "must contain d_p = 0",
    "p_g_zero.toml": "'environment.g'",
    "p_slocum_reversed.toml": "'ballast.mass_min' parameter must be below 'ballast.mass_max'",
    "p_drag_form.toml": "'elevator.drag_form' option must be one of 'abs', 'square'",
    "p_table_order.toml": "depths of 'environment.density_table' must increase",
    "p_table_row.toml": "Row 1 of the 'environment.density_table'",
    "p_table_and_gradient.toml": "'environment.density_table' or 'environment.density_gradient', not both",
    "p_stall_inside_fit.toml": "'hydrodynamics.stall_angle'",
    "p_current_huge.toml": "'environment.current_x'",
}
PARAM_COMMANDS = [
    ["trim", "--glide-angle", "25", "--piston", "0.05"],
    ["simulate", "--duration", "10", *OUT],
    ["demo", "--duration", "10", *OUT],
    ["analyze", "--glide-angle", "25", "--no-map", *OUT],
    ["mpc", "--no-baselines", "--cycles", "1", *OUT],
    ["fmu", "build", "--out", "{out}/x.fmu"],
]
for name, text in PARAM_DEFECTS.items():
    for command in PARAM_COMMANDS:
        if name == "p_slocum_reversed.toml" and command[0] != "trim":
            continue
        case([*command, "--params", f"{{files}}/{name}"], text)
for command in PARAM_COMMANDS:
    case([*command, "--params", "{files}/no_such_file.toml"], "no_such_file.toml")

# -- settings-file defects through mpc and cosim
SETTINGS_DEFECTS = {
    "s_huge_int.toml": "'mpc.sample_time'",
    "s_horizon_zero.toml": "'mpc.horizon'",
    "s_horizon_float.toml": "'mpc.horizon' setting must be an integer",
    "s_unknown.toml": "unknown setting 'mpc.horizonn'",
    "s_unknown_section.toml": "unknown setting 'controller'",
    "s_weight_negative.toml": "'mpc.weights.theta'",
    "s_weight_unknown.toml": "'mpc.weights.thrust_force'",
    "s_weight_path.toml": "'mpc.weights.z'",
    "s_noise_tiny.toml": "'estimator.measurements.z'",
    "s_noise_zero.toml": "'estimator.measurements.theta'",
    "s_measure_unknown.toml": "'estimator.measurements.speed'",
    "s_measure_other_vehicle.toml": "'estimator.measurements.m_b'",
    "s_old_key.toml": "estimator.measurements.z",
    "s_process_unknown.toml": "'estimator.process_noise.wind'",
    "s_mode.toml": "'mpc.mode'",
    "s_short_mission.toml": "'mission.max_duration'",
    "s_depths_reversed.toml": "mission.shallow_depth",
    "s_glide_degrees.toml": "'mission.glide_angle'",
    "s_blocks.toml": "'mpc.blocks'",
    "s_stride.toml": "'mpc.soft_stride'",
    "s_envelope.toml": "'mpc.envelope.pitch_min'",
    "s_not_toml.toml": "not valid TOML",
    "s_table_scalar.toml": "'mpc'",
    "s_piston_end.toml": "'mission.piston_dive'",
    "s_no_weight.toml": "'mpc.weights.delta_cmd'",
    "s_osqp_iter.toml": "'mpc.osqp.max_iter'",
    "s_bool.toml": "'mpc.osqp.polishing'",
    "s_binary.toml": "s_binary.toml",
}
for name, text in SETTINGS_DEFECTS.items():
    case(["mpc", "--no-baselines", "--settings", f"{{files}}/{name}", *OUT], text)
for name in ("s_huge_int.toml", "s_weight_unknown.toml", "s_noise_tiny.toml", "s_short_mission.toml",
             "s_not_toml.toml"):
    case(["cosim", "--fmu", "{fmu}", "--settings", f"{{files}}/{name}", *OUT], SETTINGS_DEFECTS[name])
case(["mpc", "--settings", "{files}/no_such_settings.toml", *OUT], "no_such_settings.toml")

# -- output folders that cannot be written: every command that writes
WRITERS = {
    "simulate": (["simulate", "--duration", "5"], "simulation.csv"),
    "demo": (["demo", "--duration", "5"], "elevator_effect.csv"),
    "fit-hydro": (["fit-hydro", "{files}/h_good.csv"], "hydro_fit.toml"),
    "analyze": (["analyze", "--glide-angle", "25", "--no-map"], "analysis.json"),
    "mpc": (["mpc", "--no-baselines", "--cycles", "1", "--depth", "2:6"], "mission_mpc.csv"),
    "cosim": (["cosim", "--fmu", "{fmu}", "--cycles", "1"], "difference.json"),
}
for command, (argv, result) in WRITERS.items():
    case([*argv, "--out", "{out}/keep.txt"], "keep.txt': exists and is not a folder")
    case([*argv, "--out", "{out}/keep.txt/below"], "'{out}/keep.txt' is a file, not a folder")
    case([*argv, "--out", "/proc/htauv_results"], "/proc")
    case([*argv, "--out", "{out}/taken"], f"'{{out}}/taken/{result}' is a folder")
case(["fmu", "build", "--out", "{out}/keep.txt/x.fmu"], "'{out}/keep.txt' is a file, not a folder")
case(["fmu", "build", "--out", "/proc/htauv.fmu"], "/proc")
case(["fmu", "build", "--out", "{out}/taken.fmu"], "taken.fmu")
case(["fmu", "build", "--out", "{out}/x.zip"], "must end in '.fmu'")

# -- values and what they lead to
for argv, text in [
    (["simulate", "--duration", "1e9", *OUT], "--duration"),
    (["simulate", "--dt", "1e-300", *OUT], "--dt"),
    (["simulate", "--dt", "20", "--duration", "10", *OUT], "--dt must not exceed --duration"),
    (["simulate", "--duration", "0", *OUT], "--duration"),
    (["simulate", "--duration", "-5", *OUT], "--duration"),
    (["simulate", "--duration", "nan", *OUT], "--duration"),
    (["simulate", "--duration", "ten", *OUT], "--duration"),
    (["simulate", "--rtol", "0", *OUT], "--rtol"),
    (["simulate", "--atol", "-1", *OUT], "--atol"),
    (["simulate", "--method", "euler", *OUT], "--method"),
    (["simulate", "--elevator-cmd", "inf", *OUT], "--elevator-cmd"),
    (["simulate", "--inputs", "{files}/i_good_bom_crlf.csv", "--elevator-cmd", "20", *OUT],
     "--elevator-cmd cannot be combined with --inputs"),
    (["simulate", "--inputs", "{files}/i_good_bom_crlf.csv", "--piston-speed-cmd", "0.001", *OUT],
     "--piston-speed-cmd cannot be combined with --inputs"),
    (["simulate", "--params", "slocum", "--elevator-cmd", "5", *OUT], "--elevator-cmd"),
    (["simulate", "--thrust-cmd", "nan", *OUT], "--thrust-cmd"),
    (["simulate", "--params", "slocum", "--thrust-cmd", "3", *OUT], "--thrust-cmd needs a vehicle with thrusters"),
    (["simulate", "--inputs", "{files}/i_good_bom_crlf.csv", "--thrust-cmd", "3", *OUT],
     "--thrust-cmd cannot be combined with --inputs"),
    (["simulate", "--hover", "--depth", "30", "--glide-angle", "20", *OUT],
     "The '--glide-angle' flag does not apply with --hover"),
    (["simulate", "--level", "--depth", "30", *OUT], "The '--level' flag needs --speed M_S and --depth M"),
    (["simulate", "--level", "--hover", "--depth", "30", *OUT], "not allowed with argument"),
    (["demo", "--duration", "1e15", *OUT], "--duration"),
    (["demo", "--piston", "0.5", *OUT], "'piston'"),
    (["demo", "--piston", "-0.01", *OUT], "--piston"),
    (["demo", "--deflections", "40", *OUT], "deflections"),
    (["demo", "--deflections", "5", "5", *OUT], "--deflections must be distinct"),
    (["demo", "--deflections", "5.2", "5.4", *OUT], "--deflections must be distinct"),
    (["demo", "--params", "slocum", *OUT], "needs an elevator and a piston"),
    (["analyze", "--glide-angle", "25", "--map-size", "100000", "100000", *OUT], "--map-size"),
    (["analyze", "--glide-angle", "95", *OUT], "--glide-angle"),
    (["analyze", "--glide-angle", "25", "--measured", "nope", *OUT], "--measured"),
    (["analyze", "--glide-angle", "25", "--measured", ",", *OUT], "--measured"),
    (["analyze", "--glide-angle", "25", "--map-angles", "50", "10", *OUT], "--map-angles"),
    (["analyze", "--glide-angle", "25", "--map-speeds", "2", "1", *OUT], "--map-speeds"),
    (["analyze", "--glide-angle", "25", "--map-size", "0", "3", *OUT], "--map-size"),
    (["analyze", "--glide-angle", "60", "--no-map", *OUT], "no steady dive with glide angle 60 deg"),
    (["analyze", "--glide-angle", "25", "--speed", "5", "--no-map", *OUT], "speed 5 m/s"),
    (["analyze", *OUT], "--glide-angle"),
    # level flight and hover: the flags that fix them, and what they cannot reach
    (["analyze", "--level", "--speed", "1", *OUT], "'--level' flag needs --speed M_S and --depth M"),
    (["analyze", "--level", "--depth", "30", *OUT], "Got no --speed"),
    (["analyze", "--hover", *OUT], "'--hover' flag needs --depth M"),
    (["analyze", "--hover", "--glide-angle", "25", "--depth", "30", *OUT],
     "--glide-angle: not allowed with argument --hover"),
    (["analyze", "--level", "--hover", "--depth", "30", *OUT], "--hover: not allowed with argument --level"),
    (["analyze", "--hover", "--depth", "30", "--speed", "1", *OUT], "'--speed' flag does not apply with --hover"),
    (["analyze", "--hover", "--depth", "30", "--pitch", "5", *OUT], "'--pitch' flag does not apply with --hover"),
    (["analyze", "--hover", "--depth", "30", "--climb", *OUT], "'--climb' flag does not apply with --hover"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--map-angles", "15", "45", *OUT],
     "'--map-angles' flag does not apply with --level"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--map-size", "3", "3", *OUT],
     "Got --map-size 3 3"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--params", "slocum", *OUT],
     "'--level' flag needs a vehicle with thrusters"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--params", "{files}/ok_no_thruster.toml", *OUT],
     "ok_no_thruster.toml, whose set 'htauv' has none"),
    (["analyze", "--level", "--speed", "2", "--depth", "30", *OUT], "the fastest level flight is 1.285 m/s"),
    (["analyze", "--level", "--speed", "1", "--depth", "-5", *OUT], "'--depth' flag must be at least 0 m"),
    (["analyze", "--hover", "--depth", "-1", *OUT], "Got -1.0 instead"),
    (["analyze", "--level", "--speed", "1", "--depth", "nan", *OUT], "--depth"),
    (["analyze", "--level", "--speed", "-1", "--depth", "30", *OUT], "--speed"),
    (["analyze", "--level", "--speed", "25", "--depth", "30", *OUT], "'--speed' flag must be in (0, 20] m/s"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--pitch", "95", *OUT],
     "'--pitch' flag must be in (-90, 90) deg. Got 95.0"),
    (["analyze", "--level", "--speed", "1", "--depth", "30", "--pitch", "4", *OUT], "beyond the piston stroke limit"),
    (["analyze", "--glide-angle", "25", "--pitch", "3", *OUT], "'--pitch' flag applies with --level"),
    (["analyze", "--hover", "--depth", "30", "--measured", "pitch", *OUT], "--measured"),
    (["mpc", "--seed", "-1", *OUT], "--seed"),
    (["mpc", "--seed", "1.5", *OUT], "--seed"),
    (["mpc", "--cycles", "0", *OUT], "--cycles"),
    (["mpc", "--horizon", "0", *OUT], "'mpc.horizon'"),
    (["mpc", "--blocks", "50", *OUT], "'mpc.blocks'"),
    (["mpc", "--mode", "nmpc", *OUT], "--mode"),
    (["mpc", "--depth", "50:5", *OUT], "--depth"),
    (["mpc", "--depth", "fifty", *OUT], "--depth"),
    (["mpc", "--depth", "5:50:70", *OUT], "--depth"),
    (["mpc", "--glide-angle", "95", *OUT], "--glide-angle"),
    (["mpc", "--glide-angle", "60", *OUT], "'mission.glide_angle'"),
    (["mpc", "--glide-angle", "5", *OUT], "no steady glide at a glide angle of 5.00 deg"),
    (["mpc", "--params", "slocum", *OUT], "the sawtooth mission needs a vehicle with an elevator and a piston"),
    (["fmu", "build", "--step-size", "1e-7", "--out", "{out}/x.fmu"], "--step-size"),
    (["fmu", "build", "--step-size", "0", "--out", "{out}/x.fmu"], "--step-size"),
    (["fmu", "build", "--fmi", "4", "--out", "{out}/x.fmu"], "--fmi"),
    (["fmu", "build", "--interface", "me2", "--out", "{out}/x.fmu"], "--interface"),
    (["fmu", "build", "--cc", "true", "--out", "{out}/x.fmu"], "produced no file"),
    (["fmu", "build", "--cc", "no-such-compiler", "--out", "{out}/x.fmu"], "no C compiler found"),
    (["fmu", "build"], "--out"),
    (["trim", "--glide-angle", "12", "--piston", "0.05"], "feasible glide angles lie between 16.66 deg and 33.24 deg"),
    (["trim", "--glide-angle", "30"], "piston stroke limit"),
    (["trim", "--glide-angle", "5"], "no steady glide at a glide angle of 5.00 deg"),
    (["trim", "--glide-angle", "25", "--speed", "0.5", "--piston", "0.05"], "exactly 2 fixed quantities"),
    (["trim"], "exactly 2 fixed quantities"),
    (["trim", "--glide-angle", "0"], "--glide-angle"),
    (["trim", "--glide-angle", "-25"], "--glide-angle"),
    (["trim", "--glide-angle", "90"], "'glide_angle'"),
    (["trim", "--speed", "0.5", "--net-buoyancy", "0"], "zero net buoyancy"),
    (["trim", "--speed", "0.5", "--net-buoyancy", "-0.5"], "cannot dive"),
    (["trim", "--glide-angle", "25", "--piston", "0.2"], "piston stroke limit"),
    (["trim", "--glide-angle", "25", "--slider", "0.02"], "'slider' applies to the slocum kind"),
    (["trim", "--params", "slocum", "--glide-angle", "25", "--piston", "0.02"], "'piston' applies to the htauv"),
    (["trim", "--params", "slocum", "--glide-angle", "25", "--elevator", "5"], "'elevator' applies to the htauv"),
    (["trim", "--glide-angle", "25", "--piston", "nan"], "--piston"),
    (["trim", "--glide-angle", "25", "--depth", "inf", "--piston", "0.05"], "--depth"),
    (["trim", "--glide-angle", "25", "--net-buoyancy", "0.5", "--piston", "0.05"], "not both"),
    (["trim", "--speed", "30", "--piston", "0.05"], "'speed'"),
    (["trim", "--pitch", "nan"], "--pitch"),
    (["trim", "--pitch", "ten"], "--pitch"),
    (["trim", "--pitch", "95"], "'pitch' argument must be in"),
    (["trim", "--pitch", "-10", "--glide-angle", "25", "--piston", "0.05"], "exactly 2 fixed quantities"),
    (["trim", "--pitch", "20"], "no steady dive with pitch 20 deg"),
    (["trim", "--pitch", "-10", "--climb"], "feasible pitches lie between"),
    (["trim", "--level", "--speed", "1"], "'--level' flag needs --speed M_S and --depth M: the level flight's speed"),
    (["trim", "--level", "--depth", "30"], "Got no --speed"),
    (["trim", "--level"], "Got no --speed and no --depth"),
    (["trim", "--hover"], "'--hover' flag needs --depth M: the hover's depth. Got no --depth"),
    (["trim", "--level", "--hover", "--depth", "30"], "--hover: not allowed with argument --level"),
    (["trim", "--hover", "--depth", "30", "--glide-angle", "25"], "'--glide-angle' flag does not apply with --hover"),
    (["trim", "--hover", "--depth", "30", "--speed", "0.5"], "'--speed' flag does not apply with --hover"),
    (["trim", "--hover", "--depth", "30", "--pitch", "5"], "'--pitch' flag does not apply with --hover"),
    (["trim", "--hover", "--depth", "30", "--piston", "0.01"], "Got --piston 0.01"),
    (["trim", "--hover", "--depth", "30", "--net-buoyancy", "0.1"], "'--net-buoyancy' flag does not apply"),
    (["trim", "--hover", "--depth", "30", "--elevator", "5"], "'--elevator' flag does not apply"),
    (["trim", "--hover", "--depth", "30", "--climb"], "'--climb' flag does not apply with --hover"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--glide-angle", "25"],
     "'--glide-angle' flag does not apply with --level: a level flight is fixed by --speed, --depth"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--piston", "0.05"], "'--piston' flag does not apply"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--slider", "0.01"], "'--slider' flag does not apply"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--climb"], "'--climb' flag does not apply with --level"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--params", "slocum"],
     "'--level' flag needs a vehicle with thrusters (a [thruster] section in the parameter set). Got --params slocum"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--params", "{files}/ok_no_thruster.toml"],
     "ok_no_thruster.toml, whose set 'htauv' has none"),
    (["trim", "--level", "--speed", "2", "--depth", "30"],
     "it needs thrust = 24.22 N, beyond the thrust limit [0, 10] N; the fastest level flight is 1.285 m/s"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--params", "{files}/ok_weak_thruster.toml"],
     "beyond the thrust limit [0, 2] N; the fastest level flight is"),
    (["trim", "--level", "--speed", "1.0", "--depth", "-5"],
     "'--depth' flag must be at least 0 m with --level. Got -5.0"),
    (["trim", "--hover", "--depth", "-0.5"], "'--depth' flag must be at least 0 m with --hover. Got -0.5"),
    (["trim", "--hover", "--depth", "inf"], "--depth"),
    (["trim", "--level", "--speed", "0", "--depth", "30"], "--speed"),
    (["trim", "--level", "--speed", "fast", "--depth", "30"], "--speed"),
    (["trim", "--level", "--speed", "21", "--depth", "30"], "'--speed' flag must be in (0, 20] m/s with --level"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--pitch", "-90"], "'--pitch' flag must be in (-90, 90) deg"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--pitch", "nan"], "--pitch"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--pitch", "4"],
     "no level flight at 1 m/s and 30 m, pitch 4 deg: it needs d_p = 0.07554 m, beyond the piston stroke limit"),
    (["trim", "--level", "--speed", "1", "--depth", "30", "--params", "nosuch"], "unknown parameter set 'nosuch'"),
    (["trim", "--hover", "--depth", "30", "--params", "{files}/p_missing_key.toml"], "'hydrodynamics.KD0'"),
    (["trim", "--hover", "--depth", "300", "--params", "{files}/ok_stratified.toml"],
     "no hover at 300 m: neutral buoyancy needs d_p = 0.06824 m, beyond its travel [-0.06, 0.06]"),
    (["analyze", "--hover", "--depth", "300", "--params", "{files}/ok_stratified.toml", *OUT], "no hover at 300 m"),
    (["demo", "--from-rest", "--params", "slocum", *OUT], "needs an elevator and a piston"),
    (["demo", "--from-rest", "--piston", "0.5", *OUT], "'piston'"),
    (["mpc", "--from-rest", "--params", "slocum", *OUT], "htauv"),
    (["fit-hydro", "{files}/h_good.csv", "--munk", "drop", *OUT], "--munk"),
    (["fit-hydro", "{files}/h_good.csv", "--drag-form", "cube", *OUT], "--drag-form"),
    (["fit-hydro", "{files}/h_good.csv", "--params", "nosuch", *OUT], "unknown parameter set 'nosuch'"),
    (["fit-hydro", "{files}/h_good.csv", "--params", "{files}/p_drag_form.toml", *OUT], "'elevator.drag_form'"),
    (["fit-hydro", "{files}/h_good.csv", "--write-params", "{out}/taken", *OUT], "--write-params '{out}/taken'"),
    (["fit-hydro", "{files}/h_good.csv", "--write-params", "{out}/keep.txt/p.toml", *OUT],
     "--write-params '{out}/keep.txt': exists and is not a folder"),
    (["fit-hydro", "{files}/h_too_few_rows.csv", "--write-params", "{out}/new.toml", *OUT], "at least 4"),
    (["nosuchcommand"], "invalid choice"),
    (["mpc", "--no-such-flag"], "--no-such-flag"),
]:
    case(argv, text)

# -- readers: input tables and hydrodynamic tables
for name, text in [
    ("i_missing_column.csv", "piston_speed_cmd"),
    ("i_unknown_column.csv", "elevator"),
    ("i_not_number.csv", "column 'delta_cmd'"),
    ("i_nan.csv", "column 'delta_cmd'"),
    ("i_decreasing.csv", "column 't' must be strictly increasing"),
    ("i_short_row.csv", "line 2"),
    ("i_empty.csv", "empty"),
    ("i_header_only.csv", "no data rows"),
    ("i_latin1.csv", "i_latin1.csv"),
    ("i_binary.csv", "i_binary.csv"),
    ("i_long_cell.csv", "line 2"),
    ("i_unknown_unit.csv", "furlong"),
    ("i_utf16.csv", "i_utf16.csv"),
    ("i_duplicate.csv", "delta_cmd"),
    ("i_unclosed_quote.csv", "line 2"),
    ("i_inf_time.csv", "column 't'"),
    ("no_such_table.csv", "no such input table"),
]:
    case(["simulate", "--duration", "10", "--inputs", f"{{files}}/{name}", *OUT], text)
for name, text in [
    ("h_huge_speed.csv", "column 'V'"),
    ("h_huge_lift.csv", "column 'L'"),
    ("h_zero_speed.csv", "column 'V'"),
    ("h_degrees_unsaid.csv", "column 'alpha'"),
    ("h_missing_column.csv", "M"),
    ("h_no_header.csv", "no header"),
    ("h_empty.csv", "h_empty.csv"),
    ("h_too_few_rows.csv", "at least 4"),
    ("h_no_elevator.csv", "cannot identify"),
    ("h_bad_unit.csv", "furlong"),
    ("h_not_number.csv", "column 'delta'"),
    ("h_binary.csv", "h_binary.csv"),
    ("h_latin1.csv", "h_latin1.csv"),
    ("no_such_table.csv", "no_such_table.csv"),
]:
    case(["fit-hydro", f"{{files}}/{name}", *OUT], text)
case(["fit-hydro", "{files}/h_good.csv", "--weighting", "square", *OUT], "--weighting")
case(["fit-hydro", *OUT], "TABLE.csv")

# -- flight logs and flags of calibrate
FIT = ["--fit", "hydrodynamics.KD0"]
for name, text in [
    ("l_short.csv", "too short: expected at least 10 data rows, got 2"),
    ("l_nan.csv", "column 'theta': value 'nan' is not finite"),
    ("l_units.csv", "column 'z [deg]' has unit 'deg'"),
    ("l_missing.csv", "header lacks column(s) d_p"),
    ("l_time.csv", "column 't' must be strictly increasing"),
    ("l_flat.csv", "no steady segments"),
    ("no_such_log.csv", "no_such_log.csv"),
]:
    case(["calibrate", f"{{files}}/{name}", *FIT, *OUT], text)
case(["calibrate", "{files}/l_flat.csv", "--fit", "hydrodynamics.KX", *OUT], "'hydrodynamics.KX'")
case(["calibrate", "{files}/l_flat.csv", "--fit", "hydrodynamics.KD0,", *OUT], "--fit")
case(["calibrate", "{files}/l_flat.csv", *FIT, "--settle", "-1", *OUT], "--settle")
case(["calibrate", "{files}/l_flat.csv", *OUT], "--fit")
case(["calibrate", "{files}/l_flat.csv", *FIT, "--out", "{out}/keep.txt"], "keep.txt': exists and is not a folder")
