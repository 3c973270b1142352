"""Helpers of the C core's tests (``test_mpc_c_backend.py``, ``test_mpc_export.py``): the short sawtooth of the
core's settings, a plan with every leg kind once, and the recorded closed loop the core replays.

The fixtures built from them (``core_settings``, ``core_sawtooth_record``) are in ``conftest.py``, once per
session.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.missions.closed_loop import run_mission
from controller.mpc.controller import MpcController
from controller.mpc.export.build import core_settings_file
from controller.settings import load_settings, replace_settings
from plant import GliderModel

SHORT_MISSION = {"cycles": 2, "deep_depth": 20.0}
"""The short sawtooth (two cycles, 5-20 m) the core's tests fly, over the core's own settings."""

LEGS_PLAN = """
name = "legs"
[start]
depth = 0.0
rest = true
[envelope]
top = 0.0
bottom = 30.0
[[legs]]
kind = "glide"
cycles = 1
shallow_depth = 4.0
deep_depth = 16.0
[[legs]]
kind = "descend"
depth = 18.0
[[legs]]
kind = "inspect"
depth = 18.0
speed = 1.0
distance = 40.0
[[legs]]
kind = "hover"
depth = 18.0
duration = 30.0
[[legs]]
kind = "surface"
"""
"""Every leg kind once, short (about 600 samples): every mode and every switch of the survey plan."""

RECORD_DROPOUT = 0.02
"""Probability of a sensor dropout per signal and step in the recorded loop."""


def short_core_settings():
    """The core's settings (``controller/mpc/export/core.toml``) over :data:`SHORT_MISSION`."""
    return replace_settings(load_settings(core_settings_file()), mission=SHORT_MISSION)


def short_core_settings_text() -> str:
    """:func:`short_core_settings` as a settings file's text."""
    mission = "".join(f"{key} = {value!r}\n" for key, value in SHORT_MISSION.items())
    return core_settings_file().read_text() + "\n[mission]\n" + mission


def recorded_loop(model: GliderModel, settings: Any, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """A closed loop of the Python controller with noise and :data:`RECORD_DROPOUT` dropouts: its sample times
    (n,) and measurements (n, ny), the columns in the controller's ``measured`` order."""
    ctrl = MpcController(model, settings)
    res = run_mission(ctrl, noise=True, dropout=RECORD_DROPOUT, seed=seed)
    return res.log["t"], np.column_stack([res.log[f"{name}_meas"] for name in ctrl.measured])
