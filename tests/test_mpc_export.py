"""``htauv mpc export``: the C core as a library folder, built with CMake and the system compiler (the
project's own C with -Wall -Wextra -Werror), its example main.c replaying a recorded CSV of measurements,
mode and set points, and printing the Python controller's commands (to 1e-9 of each input's range; by
construction the same bits); the folder's licence and README; settings it cannot bake refused by the command.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess

import numpy as np
import pytest
from core_support import LEGS_PLAN, short_core_settings_text

from controller.modes.sawtooth import SawtoothMission
from controller.mpc.controller import MpcController
from controller.mpc.export.commanded import CommandedMission
from controller.mpc.export.library import OSQP_LICENSE, write_replay_csv
from controller.mpc.export.tables import GLIDE_MODE, SETPOINT_NAMES
from controller.settings import load_settings, replace_settings
from htauv_cli.main import main

COMMAND_TOL = 1e-9
"""Largest difference of a printed command from the Python controller's, as a fraction of the input's range."""

STEPS = 260
"""Samples replayed (130 s: a dive, its turn and part of the climb)."""


@pytest.fixture(scope="module")
def settings_file(tmp_path_factory):
    """The core's settings over a short sawtooth (5-20 m)."""
    path = tmp_path_factory.mktemp("settings") / "core.toml"
    path.write_text(short_core_settings_text())
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory, settings_file):
    out = tmp_path_factory.mktemp("export") / "htauv_mpc"
    assert main(["mpc", "export", "--settings", str(settings_file), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def replay_binary(exported):
    cmake = shutil.which("cmake")
    assert cmake, "cmake is needed (.ci/system_deps.sh installs it)"
    build = exported / "build"
    for cmd in ([cmake, "-S", str(exported), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release"],
                [cmake, "--build", str(build), "-j", "2"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return build / "htauv_mpc_replay"


def test_the_folder_holds_sources_build_files_licence_and_readme(exported):
    for name in ("htauv_mpc.h", "htauv_mpc.c", "htauv_mpc_config.h", "htauv_mpc_data.c", "htauv_mpc_nav.c",
                 "main.c", "CMakeLists.txt", "Makefile", "README.txt", OSQP_LICENSE):
        assert (exported / name).is_file(), name
    assert "Apache License" in (exported / OSQP_LICENSE).read_text()
    readme = (exported / "README.txt").read_text()
    assert "mpc.osqp.polishing = False" in readme and "max_iter = 1500" in readme
    header = (exported / "htauv_mpc.h").read_text()
    for function in ("htauv_mpc_init", "htauv_mpc_step", "htauv_mpc_reset"):
        assert f"{function}(" in header
    config = (exported / "htauv_mpc_config.h").read_text()
    assert '#define HTAUV_MPC_INPUT_NAMES {"delta_cmd", "piston_speed_cmd", "thrust_cmd"}' in config


def test_main_replays_a_recorded_csv_with_the_python_commands(model, settings_file, core_settings,
                                                              core_sawtooth_record, replay_binary, tmp_path):
    settings = load_settings(settings_file)
    assert settings == core_settings  # the settings the record was flown with
    t, y = (a[:STEPS].copy() for a in core_sawtooth_record)
    y[100:102] = math.nan  # every sensor lost twice
    sp = np.full(len(SETPOINT_NAMES), math.nan)
    s = settings.mission
    for name, value in (("shallow_depth", s.shallow_depth), ("deep_depth", s.deep_depth),
                        ("glide_angle", s.glide_angle)):
        sp[SETPOINT_NAMES.index(name)] = value
    mission = CommandedMission(SawtoothMission(model, s), s.turn_lead_time)
    python = MpcController(model, replace_settings(settings, mpc={"backend": "python"}), mission)
    mission.command(GLIDE_MODE, sp)
    expected = np.array([python.step(tk, yk) for tk, yk in zip(t, y)])
    csv = tmp_path / "input.csv"
    write_replay_csv(csv, t, [GLIDE_MODE] * STEPS, np.tile(sp, (STEPS, 1)), y, python.measured)
    proc = subprocess.run([str(replay_binary), str(csv)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == "t,delta_cmd,piston_speed_cmd,thrust_cmd,phase,qp_status,iterations,fallback"
    printed = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    ranges = np.array([a.high - a.low for a in model.actuators])
    assert float(np.max(np.abs(printed[:, 1:4] - expected) / ranges)) <= COMMAND_TOL
    np.testing.assert_array_equal(printed[:, 4], python.log()["phase"])
    assert len(set(printed[:, 4])) == 2  # the turn


def _memcheck(binary, folder, n: int) -> tuple[int, int]:
    """Run the example on ``n`` samples under memcheck; ``(allocations, output lines)``."""
    rng = np.random.default_rng(4)
    y = np.column_stack([np.linspace(0.0, 8.0, n), np.full(n, -0.3), np.zeros(n), np.full(n, 0.05),
                         np.full(n, 0.1)]) + rng.normal(0.0, 0.01, (n, 5))
    y[::7, 1] = math.nan
    sp = np.tile([5.0, 20.0, 0.4363, math.nan, math.nan, math.nan], (n, 1))
    csv = folder / f"input_{n}.csv"
    write_replay_csv(csv, np.arange(n) * 0.5, [GLIDE_MODE] * n, sp, y, ["z", "theta", "q", "d_p", "delta"])
    proc = subprocess.run(["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=all",
                           "--error-exitcode=3", str(binary), str(csv)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    match = re.search(r"total heap usage: ([\d,]+) allocs", proc.stderr)
    assert match is not None, proc.stderr[-2000:]
    return int(match.group(1).replace(",", "")), len(proc.stdout.strip().splitlines())


def test_replay_runs_clean_under_valgrind(replay_binary, tmp_path):
    """The library's example under memcheck: no invalid access, no leak, and as many heap allocations over
    40 samples as over 5 (the C library's own file and stdout buffers; the core allocates nothing)."""
    assert shutil.which("valgrind"), "valgrind is needed (.ci/system_deps.sh installs it)"
    short, long = _memcheck(replay_binary, tmp_path, 5), _memcheck(replay_binary, tmp_path, 40)
    assert short[0] == long[0]
    assert (short[1], long[1]) == (6, 41)


def test_a_plan_bakes_every_phase_of_its_legs(tmp_path, settings_file):
    """``--plan``: one phase per leg phase (a glide's dive and climb, a descent, level flight, a hover, a
    climb to the surface), each listed in the README with its leg."""
    plan = tmp_path / "plan.toml"
    plan.write_text(LEGS_PLAN)
    out = tmp_path / "core"
    assert main(["mpc", "export", "--settings", str(settings_file), "--plan", str(plan), "--out", str(out)]) == 0
    assert "#define HTAUV_MPC_NPHASES 6 " in (out / "htauv_mpc_config.h").read_text()
    readme = (out / "README.txt").read_text()
    for line in ("0: dive   leg 0", "1: climb  leg 0", "2: dive   leg 1", "3: level  leg 2", "4: hover  leg 3",
                 "5: climb  leg 4"):
        assert line in readme, line


def test_settings_it_cannot_bake_are_refused(tmp_path, capsys):
    """The shipped settings polish OSQP's solutions: the command says which setting the core lacks."""
    out = tmp_path / "refused"
    assert main(["mpc", "export", "--out", str(out)]) != 0
    err = capsys.readouterr().err
    assert "The 'mpc.osqp.polishing' setting cannot be baked into the C core: expected False, got True" in err
    assert not out.exists()


def test_the_out_folder_must_be_empty(tmp_path, settings_file, capsys):
    (tmp_path / "stale.txt").write_text("x")
    assert main(["mpc", "export", "--settings", str(settings_file), "--out", str(tmp_path)]) != 0
    assert "The '--out' folder must be empty or absent" in capsys.readouterr().err
