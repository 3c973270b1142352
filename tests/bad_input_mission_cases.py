"""The bad command lines of the commands that fly missions, for ``tests/test_bad_input.py``: campaign
files and flags, mission plans, FMU files and co-simulation (the rest of the corpus is in
``tests/bad_input_cases.py``, in the same form). ``{fmu...}`` placeholders name the FMUs the test builds.
"""

from __future__ import annotations

from bad_input_cases import OUT
from bad_input_files import SURVEY_PLAN_PATH

__all__ = ["MISSION_CASES"]

MISSION_CASES: list[tuple[list[str], str]] = []


def case(argv: list[str], expected: str) -> None:
    MISSION_CASES.append((argv, expected))


# -- campaign files and flags: refused before any run, nothing written
CAMPAIGN_OUT = ["--out", "{out}/campaign"]
for name, text in [
    ("c_unknown_parameter.toml", "unknown parameter 'campaign.uncertain.hydrodynamics.KX'"),
    ("c_unknown_section.toml", "'campaign.uncertain.hydro'"),
    ("c_normal_leaves_range.toml", "'campaign.uncertain.hydrodynamics.KL' normal"),
    ("c_normal_leaves_range.toml", "'truncate = true'"),
    ("c_uniform_leaves_range.toml", "'campaign.uncertain.hydrodynamics.KD0' uniform"),
    ("c_grid_leaves_range.toml", "'campaign.uncertain.elevator.max_angle' grid value 2"),
    ("c_zero_runs.toml", "'campaign.runs' key must be a whole number in [1, 10000000]. Got 0"),
    ("c_no_runs.toml", "missing key 'campaign.runs'"),
    ("c_runs_string.toml", "'campaign.runs'"),
    ("c_unknown_key.toml", "unknown key 'campaign.repeats'"),
    ("c_distribution.toml", "'campaign.uncertain.hydrodynamics.KM.distribution'"),
    ("c_relative_zero_nominal.toml", "'campaign.uncertain.hydrodynamics.KM0.relative'"),
    ("c_relative_negative.toml", "'campaign.uncertain.hydrodynamics.KM.relative' key must be a positive number"),
    ("c_std_and_relative.toml", "'campaign.uncertain.hydrodynamics.KM' distribution needs exactly one of 'std'"),
    ("c_grid_with_lhs.toml", "'campaign.uncertain.hydrodynamics.KM' grid needs 'campaign.sampling"),
    ("c_sampling.toml", "'campaign.sampling'"),
    ("c_controller_kind.toml", "'campaign.controllers.MPC.kind'"),
    ("c_no_controllers.toml", "missing key 'campaign.controllers'"),
    ("c_controller_settings.toml", "The 'campaign.controllers.MPC.mpc.horizon' setting must be in [1, 250]"),
    ("c_controller_key.toml", "unknown key 'campaign.controllers.MPC.gains'"),
    ("c_mission_key.toml", "unknown setting 'campaign.mission.cyclez'"),
    ("c_mission_kind.toml", "'campaign.mission.kind'"),
    ("c_no_trim.toml", "controller 'MPC'"),
    ("c_fault_unknown.toml", "unknown key 'campaign.faults.wind'"),
    ("c_fault_group.toml", "missing key 'campaign.faults.pitch_burst.moment_coefficient'"),
    ("c_dropout_one.toml", "'campaign.faults.dropout' value must be in [0, 1)"),
    ("c_stuck_angle.toml", "'campaign.faults.stuck_elevator.angle' value must be in [-0.4363, 0.4363] rad"),
    ("c_known_flag.toml", "'campaign.uncertain.hydrodynamics.KM.known_to_controller'"),
    ("c_rk4_step.toml", "'campaign.plant.rk4_step' key must divide the sample time 0.5 s"),
    ("c_compiled_cvodes.toml", "'campaign.plant.compiled' key applies to integrator 'rk4'"),
    ("c_compiled_type.toml", "'campaign.plant.compiled' key must be true or false"),
    ("c_integrator.toml", "'campaign.plant.integrator'"),
    ("c_params_missing.toml", "no_such_params.toml"),
    ("c_not_toml.toml", "not valid TOML"),
    ("c_timeseries.toml", "'campaign.report.timeseries'"),
    ("no_such_campaign.toml", "no_such_campaign.toml"),
]:
    case(["campaign", f"{{files}}/{name}", *CAMPAIGN_OUT], text)
for argv, text in [
    (["--runs", "0"], "--runs"),
    (["--runs", "9"], "--runs 9 exceeds the campaign's lhs plan of 4 runs"),
    (["--workers", "0"], "--workers"),
    (["--executor", "threads"], "--executor"),
    (["--executor", "processes", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler applies to --executor dask"),
    (["--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "--workers"),
    (["--replay", "1", "--resume"], "--resume does not apply to --replay"),
    (["--replay", "1", "--runs", "2"], "--runs does not apply to --replay"),
    (["--replay", "-1"], "--replay"),
    (["--replay", "4"], "--replay 4: the campaign's lhs plan has runs 0 to 3"),
    (["--replay", "1", "--controller", "PID"], "no controller 'PID'"),
    (["--controller", "MPC"], "--controller applies to --replay only"),
]:
    case(["campaign", "{files}/c_good.toml", *argv, *CAMPAIGN_OUT], text)
case(["campaign", "{files}/c_good.toml", "--out", "{out}/keep.txt"], "keep.txt': exists and is not a folder")
case(["campaign", "{files}/c_good.toml", "--out", "{out}/keep.txt/below"], "'{out}/keep.txt' is a file, not a folder")
case(["campaign", "{files}/c_good.toml", "--replay", "0", "--out", "{out}/taken"],
     "'{out}/taken/mission_mpc.csv' is a folder")

# -- mission plans
for name, text in [
    ("cp_kind.toml", "legs[3]: 'kind' must be one of glide, descend, inspect, hover, surface. Got 'loiter'"),
    ("cp_unknown_key.toml", "legs[2] (inspect): unknown key 'speeed'"),
    ("cp_outside.toml", "legs[0] (glide): 'deep_depth' 70 m lies outside the depth envelope [0, 60] m"),
    ("cp_speed.toml", "legs[2] (inspect): 'speed' cannot be flown: no level flight at 5 m/s and 30 m: it needs thr"),
    ("cp_timeout.toml", "legs[3] (hover): 'timeout' 10 s is shorter than the 120 s the leg takes"),
    ("cp_descend_up.toml", "legs[1] (descend): 'depth' 3 m is not below 5 m"),
    ("plan_glide_angle.toml", "legs[0] (glide): 'glide_angle' cannot be flown"),
    ("cp_degrees.toml", "(angles are in rad, not degrees)"),
    ("plan_no_legs.toml", "'legs' must be a non-empty array of tables"),
    ("cp_not_toml.toml", "not valid TOML"),
    ("no_such_plan.toml", "mission plan '{files}/no_such_plan.toml' does not exist"),
]:
    case(["mission", f"{{files}}/{name}", *OUT], text)
for argv, text in [
    (["--params", "slocum"], "a mission plan needs a vehicle with an elevator and a piston"),
    (["--params", "{files}/no_thruster.toml"], "legs[2] (inspect): 'kind' needs thrusters"),
    (["--seed", "-1"], "--seed"),
    (["--settings", "{files}/no_such_settings.toml"], "no_such_settings.toml"),
]:
    case(["mission", str(SURVEY_PLAN_PATH), *argv, *OUT], text)
case(["mission", str(SURVEY_PLAN_PATH), "--out", "{out}/keep.txt"], "keep.txt': exists and is not a folder")
case(["mission", *OUT], "PLAN.toml")

# -- FMU files and co-simulation
for argv, text in [
    (["cosim", "--fmu", "{files}/junk.fmu", *OUT], "junk.fmu"),
    (["cosim", "--fmu", "{files}/empty.fmu", *OUT], "empty.fmu"),
    (["cosim", "--fmu", "{files}/none.fmu", *OUT], "does not exist"),
    (["cosim", "--fmu", "{fmu_nobin}", *OUT], "no binary this platform can load"),
    (["cosim", "--fmu", "{fmu_garbage}", *OUT], "no binary this platform can load"),
    (["cosim", "--fmu", "{fmu_me}", *OUT], "no Co-Simulation interface"),
    (["cosim", "--fmu", "{fmu_slocum}", *OUT], "does not match the 'htauv' model"),
    (["cosim", "--fmu", "{fmu_step03}", *OUT], "does not divide the controller's sample time"),
    (["cosim", "--fmu", "{fmu}", "--qp-tol", "0", *OUT], "--qp-tol"),
    (["cosim", "--fmu", "{fmu}", "--seed", "-3", *OUT], "--seed"),
    (["cosim", "--fmu", "{fmu}", "--cycles", "0", *OUT], "--cycles"),
    (["cosim", "--fmu", "{fmu}", "--reference", "euler", *OUT], "--reference"),
    (["cosim", *OUT], "--fmu"),
]:
    case(argv, text)

# -- mission plans flown against the FMU: refused before any run, naming the leg and key
for name, text in [
    ("cp_unknown_key.toml", "cp_unknown_key.toml: legs[2] (inspect): unknown key 'speeed'"),
    ("cp_missing_key.toml", "legs[2] (inspect): missing key 'distance'"),
    ("cp_degrees.toml", "legs[0] (glide): 'glide_angle' must be in"),
    ("cp_speed.toml", "legs[2] (inspect): 'speed' cannot be flown: no level flight at 5 m/s"),
    ("cp_descend_up.toml", "legs[1] (descend): 'depth' 3 m is not below 5 m"),
    ("cp_timeout.toml", "legs[3] (hover): 'timeout' 10 s is shorter"),
    ("cp_kind.toml", "legs[3]: 'kind' must be one of"),
    ("cp_outside.toml", "legs[0] (glide): 'deep_depth' 70 m lies outside the depth envelope"),
    ("cp_not_toml.toml", "not valid TOML"),
    ("no_such_cosim_plan.toml", "mission plan '{files}/no_such_cosim_plan.toml' does not exist"),
]:
    case(["cosim", "--fmu", "{fmu}", "--plan", f"{{files}}/{name}", *OUT], text)
for argv, text in [
    (["--cycles", "2"], "--cycles does not apply to --plan"),
    (["--params", "slocum", "--fmu", "{fmu_slocum}"], "a mission plan needs a vehicle with an elevator and a piston"),
]:
    case(["cosim", "--fmu", "{fmu}", "--plan", str(SURVEY_PLAN_PATH), *argv, *OUT], text)
case(["cosim", "--fmu", "{fmu}", "--plan", str(SURVEY_PLAN_PATH), "--out", "{out}/taken"],
     "'{out}/taken/difference.json' is a folder")
