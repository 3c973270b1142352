"""The files of the bad-input corpus (``tests/bad_input_cases.py``, ``tests/bad_input_mission_cases.py``,
``tests/test_bad_input_api.py``):
``FILES`` maps a file name to its content, written once per session into the ``{files}`` folder of
the command lines. Each is a defective parameter, settings, plan, campaign or table file (or a
valid edge case, named ``ok_*``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

HTAUV = resources.files("plant").joinpath("presets", "htauv.toml").read_text("utf-8")
SLOCUM = resources.files("plant").joinpath("presets", "slocum.toml").read_text("utf-8")

TABLE_HEADER = "V [m/s],alpha [rad],delta [rad],L [N],D [N],M [N m]\n"
TABLE_ROW = "0.5,0.05,0.1,4.1,1.7,-1.3\n"


def _table(rows: list[str]) -> str:
    return TABLE_HEADER + "".join(rows)


def _good_table() -> str:
    rows = []
    for V in (0.5, 1.0):
        for a in (-0.1, 0.0, 0.1):
            for d in (-0.2, 0.0, 0.2):
                L = (300 * a + 15 * d) * V * V
                D = (6 + 100 * a * a + 3 * abs(d)) * V * V
                M = (-120 * a - 25 * d) * V * V
                rows.append(f"{V},{a},{d},{L},{D},{M}\n")
    return _table(rows)


GOOD_TABLE = _good_table()


def _param(old: str, new: str, text: str = HTAUV) -> str:
    if old not in text:
        raise KeyError(old)
    return text.replace(old, new, 1)


CAMPAIGN = """runs = 4
sampling = "lhs"
[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 6.0
[controllers.MPC]
kind = "mpc"
[uncertain.hydrodynamics]
KM = {distribution = "uniform", relative = 0.2}
[faults]
dropout = 0.02
"""


def _campaign(old: str, new: str) -> str:
    return _param(old, new, CAMPAIGN)


SURVEY_PLAN_PATH = Path(__file__).resolve().parents[1] / "examples" / "missions" / "survey.toml"
"""The reference mission plan, which ``cosim --plan`` cases fly or spoil."""


def _survey_plan(old: str, new: str) -> str:
    """The survey plan file's text with its first ``old`` replaced."""
    return _param(old, new, SURVEY_PLAN_PATH.read_text("utf-8"))


FILES: dict[str, str | bytes] = {
    # parameter files
    "p_huge_int.toml": _param("KL0 = 0.0", "KL0 = 1" + "0" * 400),
    # valid parameter files (prefix ok_) for requests they cannot satisfy
    "ok_no_thruster.toml": HTAUV[:HTAUV.index("[thruster]")] + HTAUV[HTAUV.index("[energy]"):],
    "ok_weak_thruster.toml": _param("max_thrust = 10.0", "max_thrust = 2.0"),
    "ok_stratified.toml": _param("density_gradient = 0.0 ", "density_gradient = 0.05 "),
    "p_unknown_key.toml": _param("KL = 282.2", "KL = 282.2\nKL2 = 1.0"),
    "p_missing_key.toml": _param("KD0 = 6.056", ""),
    "p_string.toml": _param("KL = 282.2", 'KL = "big"'),
    "p_nan.toml": _param("KL = 282.2", "KL = nan"),
    "p_inf.toml": _param("KD0 = 6.056", "KD0 = inf"),
    "p_negative_mass.toml": _param("moving_mass = 3.0", "moving_mass = -1.0"),
    "p_degrees.toml": _param("max_angle = 0.4363", "max_angle = 25.0"),
    "p_reversed_stroke.toml": _param("stroke_min = -0.06 ", "stroke_min = 0.07 "),
    "p_positive_kq.toml": _param("Kq = -82.84", "Kq = 80.0"),
    "p_bool.toml": _param("max_speed = 0.002", "max_speed = true"),
    "p_kind.toml": _param('kind = "htauv"', 'kind = "submarine"'),
    "p_no_kind.toml": _param('kind = "htauv"', ""),
    "p_name_empty.toml": _param('name = "htauv"', 'name = ""'),
    "p_drag_form.toml": _param('drag_form = "square"', 'drag_form = "cubic"'),
    "p_table_order.toml": _param("density_table = []", "density_table = [[50.0, 1027.0], [20.0, 1026.0]]"),
    "p_table_row.toml": _param("density_table = []", "density_table = [[20.0]]"),
    "p_table_and_gradient.toml": _param("density_gradient = 0.0 ", "density_gradient = 0.01 ",
                                         _param("density_table = []", "density_table = [[20.0, 1026.0]]")),
    "p_stall_inside_fit.toml": _param("stall_angle = 0.3491", "stall_angle = 0.1"),
    "p_current_huge.toml": _param("current_x = 0.0 ", "current_x = 50.0 "),
    "p_section_scalar.toml": _param('name = "htauv"', 'name = "htauv"\npiston = 3',
                                    HTAUV[:HTAUV.index("[piston]")] + HTAUV[HTAUV.index("[elevator]"):]),
    "p_not_toml.toml": "[body\nmass = 3\n",
    "p_duplicate_key.toml": _param("KL = 282.2", "KL = 282.2\nKL = 301.0"),
    "p_binary.toml": b"\x00\x01\x02garbage\xff\xfe",
    "p_latin1.toml": _param('name = "htauv"', 'name = "v\xe9hicule"').encode("latin-1"),
    "p_array.toml": _param("KL = 282.2", "KL = [300.0]"),
    "p_radius.toml": _param("radius = 0.05", "radius = 0.0"),
    "p_stroke_no_zero.toml": _param("stroke_min = -0.06", "stroke_min = 0.01"),
    "p_g_zero.toml": _param("g = 9.81", "g = 0"),
    "p_slocum_reversed.toml": _param("mass_min = 0.5          # kg", "mass_min = 2.0", SLOCUM),
    # settings files
    "s_huge_int.toml": "[mpc]\nsample_time = 1" + "0" * 400 + "\n",
    "s_horizon_zero.toml": "[mpc]\nhorizon = 0\n",
    "s_horizon_float.toml": "[mpc]\nhorizon = 2.5\n",
    "s_unknown.toml": "[mpc]\nhorizonn = 2\n",
    "s_unknown_section.toml": "[controller]\nhorizon = 2\n",
    "s_weight_negative.toml": "[mpc.weights]\ntheta = -1.0\n",
    "s_weight_unknown.toml": "[mpc.weights]\nthrust_force = 1.0\n",
    "s_weight_path.toml": "[mpc.weights]\nz = 1.0\n",
    "s_noise_tiny.toml": "[estimator.measurements]\nz = 1e-300\n",
    "s_noise_zero.toml": "[estimator.measurements]\ntheta = 0.0\n",
    "s_measure_unknown.toml": "[estimator.measurements]\nspeed = 0.1\n",
    "s_measure_other_vehicle.toml": "[estimator.measurements]\nm_b = 0.01\n",
    "s_old_key.toml": "[estimator]\nstd_z = 0.02\n",
    "s_process_unknown.toml": "[estimator.process_noise]\nwind = 0.1\n",
    "s_mode.toml": '[mpc]\nmode = "nmpc"\n',
    "s_short_mission.toml": "[mission]\nmax_duration = 0.1\n",
    "s_depths_reversed.toml": "[mission]\nshallow_depth = 60.0\n",
    "s_glide_degrees.toml": "[mission]\nglide_angle = 30.0\n",
    "s_blocks.toml": "[mpc]\nblocks = 50\n",
    "s_stride.toml": "[mpc]\nsoft_stride = 50\n",
    "s_envelope.toml": "[mpc.envelope]\npitch_min = 0.5\npitch_max = 0.1\n",
    "s_not_toml.toml": "[mpc\n",
    "s_table_scalar.toml": "mpc = 3\n",
    "s_piston_end.toml": "[mission]\npiston_dive = 0.06\n",
    "s_no_weight.toml": "[mpc.weights]\ndelta_cmd = 0.0\ndelta_cmd_move = 0.0\n",
    "s_osqp_iter.toml": "[mpc.osqp]\nmax_iter = 0\n",
    "s_bool.toml": "[mpc.osqp]\npolishing = 1\n",
    "s_binary.toml": b"\xff\xfe\x00garbage",
    # input tables (simulate --inputs)
    "i_good_bom_crlf.csv": b"\xef\xbb\xbft,delta_cmd,piston_speed_cmd\r\n0,0.1,0.001\r\n10,0.2,0.0\r\n",
    "i_missing_column.csv": "t,delta_cmd\n0,0.1\n",
    "i_unknown_column.csv": "t,delta_cmd,piston_speed_cmd,elevator\n0,0.1,0.0,1\n",
    "i_not_number.csv": "t,delta_cmd,piston_speed_cmd\n0,abc,0.0\n",
    "i_nan.csv": "t,delta_cmd,piston_speed_cmd\n0,nan,0.0\n",
    "i_decreasing.csv": "t,delta_cmd,piston_speed_cmd\n0,0.1,0.0\n5,0.1,0.0\n3,0.1,0.0\n",
    "i_short_row.csv": "t,delta_cmd,piston_speed_cmd\n0,0.1\n",
    "i_empty.csv": "",
    "i_header_only.csv": "t,delta_cmd,piston_speed_cmd\n",
    "i_latin1.csv": "t,delta_cmd,piston_speed_cmd\n0,0.1,0.0 \xe9\n".encode("latin-1"),
    "i_binary.csv": b"\x89PNG\r\n\x1a\n\x00\x00\x00",
    "i_long_cell.csv": "t,delta_cmd,piston_speed_cmd\n0," + "1" * 200000 + ",0.0\n",
    "i_unknown_unit.csv": "t,delta_cmd [furlong],piston_speed_cmd\n0,0.1,0.0\n",
    "i_utf16.csv": "t,delta_cmd,piston_speed_cmd\n0,0.1,0.0\n".encode("utf-16"),
    "i_duplicate.csv": "t,delta_cmd,delta_cmd,piston_speed_cmd\n0,0.1,0.1,0.0\n",
    "i_unclosed_quote.csv": 't,delta_cmd,piston_speed_cmd\n0,"0.1,0.0\n',
    "i_inf_time.csv": "t,delta_cmd,piston_speed_cmd\ninf,0.1,0.0\n",
    # hydrodynamic tables (fit-hydro)
    "h_huge_speed.csv": _table([TABLE_ROW, "1e200,0.05,0.1,4.1,1.7,-1.3\n"]),
    "h_huge_lift.csv": _table([TABLE_ROW, "0.5,0.05,0.1,1e300,1.7,-1.3\n"]),
    "h_zero_speed.csv": _table([TABLE_ROW, "0,0.05,0.1,4.1,1.7,-1.3\n"]),
    "h_degrees_unsaid.csv": _table([TABLE_ROW, "0.5,5.0,0.1,4.1,1.7,-1.3\n"]),
    "h_missing_column.csv": "V,alpha,delta,L,D\n0.5,0.05,0.1,4.1,1.7\n",
    "h_no_header.csv": TABLE_ROW * 3,
    "h_empty.csv": "# only a comment\n",
    "h_too_few_rows.csv": _table([TABLE_ROW, TABLE_ROW]),
    "h_no_elevator.csv": _table([f"{V},{a},0.0,1,1,1\n" for V in (0.5, 1.0) for a in (-0.1, 0.1)]),
    "h_bad_unit.csv": "V [furlong/s],alpha,delta,L,D,M\n" + TABLE_ROW,
    "h_not_number.csv": _table(["0.5,0.05,x,4.1,1.7,-1.3\n"]),
    "h_binary.csv": b"\x00" * 64,
    "h_latin1.csv": ("V,alpha,delta,L,D,M\n0.5,0.05,0.1,4.1,1.7,-1.3 \xb0\n").encode("latin-1"),
    "h_good.csv": GOOD_TABLE,
    # flight logs (calibrate)
    "l_short.csv": "t,z,theta,d_p\n0,10,0,0.03\n1,10.1,0,0.03\n",
    "l_nan.csv": "t,z,theta,d_p\n" + "".join(f"{k},{10 + k},{'nan' if k == 5 else 0},0.03\n" for k in range(12)),
    "l_units.csv": "t,z [deg],theta,d_p\n" + "".join(f"{k},{10 + k},0,0.03\n" for k in range(12)),
    "l_missing.csv": "t,z,theta\n" + "".join(f"{k},{10 + k},0\n" for k in range(12)),
    "l_time.csv": "t,z,theta,d_p\n" + "".join(f"{k if k != 6 else 4},{10 + k},0,0.03\n" for k in range(12)),
    "l_flat.csv": "t,z,theta,d_p\n" + "".join(f"{k},20,0,0.03\n" for k in range(400)),
    # campaign files
    "c_good.toml": CAMPAIGN,
    "c_unknown_parameter.toml": _campaign("KM = {", "KX = {"),
    "c_unknown_section.toml": _campaign("[uncertain.hydrodynamics]", "[uncertain.hydro]"),
    "c_normal_leaves_range.toml": _campaign('KM = {distribution = "uniform", relative = 0.2}',
                                            'KL = {distribution = "normal", std = 30.0}'),
    "c_uniform_leaves_range.toml": _campaign('KM = {distribution = "uniform", relative = 0.2}',
                                             'KD0 = {distribution = "uniform", low = -1.0, high = 8.0}'),
    "c_grid_leaves_range.toml": _campaign(
        '[uncertain.hydrodynamics]\nKM = {distribution = "uniform", relative = 0.2}',
        '[uncertain.elevator]\nmax_angle = {distribution = "grid", values = [0.3, 2.0]}'),
    "c_zero_runs.toml": _campaign("runs = 4", "runs = 0"),
    "c_no_runs.toml": _campaign("runs = 4", ""),
    "c_runs_string.toml": _campaign("runs = 4", 'runs = "4"'),
    "c_unknown_key.toml": _campaign("runs = 4", "runs = 4\nrepeats = 2"),
    "c_distribution.toml": _campaign('"uniform"', '"gauss"'),
    "c_relative_zero_nominal.toml": _campaign("KM = {", "KM0 = {"),
    "c_relative_negative.toml": _campaign("relative = 0.2", "relative = -0.2"),
    "c_std_and_relative.toml": _campaign('KM = {distribution = "uniform", relative = 0.2}',
                                         'KM = {distribution = "normal", std = 5.0, relative = 0.1}'),
    "c_grid_with_lhs.toml": _campaign('KM = {distribution = "uniform", relative = 0.2}',
                                      'KM = {distribution = "grid", values = [-130.0, -110.0]}'),
    "c_sampling.toml": _campaign('sampling = "lhs"', 'sampling = "halton"'),
    "c_controller_kind.toml": _campaign('kind = "mpc"', 'kind = "lqr"'),
    "c_no_controllers.toml": _campaign('[controllers.MPC]\nkind = "mpc"\n', ""),
    "c_controller_settings.toml": _campaign('kind = "mpc"', 'kind = "mpc"\nmpc = {horizon = 0}'),
    "c_controller_key.toml": _campaign('kind = "mpc"', 'kind = "mpc"\ngains = 3'),
    "c_mission_key.toml": _campaign("cycles = 1", "cyclez = 1"),
    "c_mission_kind.toml": _campaign("cycles = 1", 'kind = "lawnmower"'),
    "c_no_trim.toml": _campaign("cycles = 1", "cycles = 1\nglide_angle = 0.08"),
    "c_fault_unknown.toml": _campaign("dropout = 0.02", "wind = 0.02"),
    "c_fault_group.toml": _campaign("dropout = 0.02", "dropout = 0.02\n[faults.pitch_burst]\nstart = 1.0\n"
                                                      "duration = 5.0"),
    "c_dropout_one.toml": _campaign("dropout = 0.02", "dropout = 1.0"),
    "c_stuck_angle.toml": _campaign("dropout = 0.02", "dropout = 0.02\n[faults.stuck_elevator]\ntime = 10.0\n"
                                                      "angle = 0.6"),
    "c_known_flag.toml": _campaign("relative = 0.2}", "relative = 0.2, known_to_controller = 1}"),
    "c_rk4_step.toml": CAMPAIGN + '[plant]\nintegrator = "rk4"\nrk4_step = 0.3\n',
    "c_compiled_cvodes.toml": CAMPAIGN + '[plant]\ncompiled = true\n',
    "c_compiled_type.toml": CAMPAIGN + '[plant]\nintegrator = "rk4"\nrk4_step = 0.1\ncompiled = "yes"\n',
    "c_integrator.toml": CAMPAIGN + '[plant]\nintegrator = "euler"\n',
    "c_params_missing.toml": _campaign("runs = 4", 'runs = 4\nparams = "no_such_params.toml"'),
    "c_not_toml.toml": "runs = [\n",
    "c_timeseries.toml": CAMPAIGN + "[report]\ntimeseries = [-1]\n",
    # mission plans flown against the FMU (cosim --plan)
    "cp_unknown_key.toml": _survey_plan("speed = 1.0", "speeed = 1.0"),
    "cp_missing_key.toml": _survey_plan("distance = 200.0", ""),
    "cp_degrees.toml": _survey_plan("glide_angle = 0.4363", "glide_angle = 25.0"),
    "cp_speed.toml": _survey_plan("speed = 1.0", "speed = 5.0"),
    "cp_descend_up.toml": _survey_plan("depth = 30.0", "depth = 3.0"),
    "cp_timeout.toml": _survey_plan("duration = 120.0", "duration = 120.0\ntimeout = 10.0"),
    "cp_kind.toml": _survey_plan('kind = "hover"', 'kind = "loiter"'),
    "cp_outside.toml": _survey_plan("deep_depth = 50.0", "deep_depth = 70.0"),
    "cp_not_toml.toml": "[[legs]\n",
    # mission plans (htauv mission; the cp_ files above serve it too)
    "plan_glide_angle.toml": _survey_plan("glide_angle = 0.4363", "glide_angle = 0.05"),
    "plan_no_legs.toml": 'name = "empty"\n',
    "no_thruster.toml": HTAUV[:HTAUV.index("[thruster]")] + HTAUV[HTAUV.index("[energy]"):],
    # FMU files
    "junk.fmu": b"not a zip archive",
    "empty.fmu": b"",
}
