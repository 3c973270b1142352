"""Shared fixtures, each built once per test session: the two preset models, their 25 deg glides, the
survey plan's flight, the plant and controller FMU variants and the open-loop case of the FMU checks.

The tests run on one BLAS thread, they and the commands and workers they start, unless the run names its
own count (``OMP_NUM_THREADS`` or ``OPENBLAS_NUM_THREADS``, README "Set-up"): the products here are small
(40-stage horizons) and a second thread costs more in waking and waiting than it saves (the LTV mission's
first 60 s: 13.1 s with two threads on the 2 shared cores, 4.4 s with one).
"""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from plant import GliderModel, load_params
from plant.trim import TrimPoint, steady_glide

if not {"OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"} & set(os.environ):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"  # the libraries loaded from here on and every child process
    threadpool_limits(limits=1, user_api="blas")  # the ones this process has loaded already

ROOT = Path(__file__).resolve().parents[1]
"""The repository."""

GLIDE_ANGLE = math.radians(25.0)
"""Glide angle of the shared trims (rad)."""

PISTON_SET_POINT = 0.048
"""HTAUV piston displacement of the shared trims (m): 0.8 of the 0.06 m half stroke, away from the end-stop kink."""

SLOCUM_SPEED = 0.3
"""Slocum glide speed of the shared trims (m/s): the published 25 deg dive of the Leonard-Graver glider."""


@pytest.fixture(scope="session")
def htauv_model() -> GliderModel:
    return GliderModel(load_params("htauv"))


@pytest.fixture(scope="session")
def slocum_model() -> GliderModel:
    return GliderModel(load_params("slocum"))


@pytest.fixture(scope="session")
def model(htauv_model) -> GliderModel:
    """The htauv model, under the name the controller tests use."""
    return htauv_model


@pytest.fixture(scope="session")
def settings():
    """The shipped controller settings (3 cycles between 5 and 50 m at 25 deg); modules may override."""
    from controller.settings import load_settings

    return load_settings()


@pytest.fixture(scope="session")
def glide_trims(htauv_model, slocum_model) -> dict[str, tuple[GliderModel, TrimPoint]]:
    """``{"htauv-dive" | "htauv-climb" | "slocum-dive" | "slocum-climb": (model, trim)}``: 25 deg glides."""
    return {
        "htauv-dive": (htauv_model, steady_glide(htauv_model, glide_angle=GLIDE_ANGLE, piston=PISTON_SET_POINT)),
        "htauv-climb": (htauv_model, steady_glide(htauv_model, glide_angle=GLIDE_ANGLE, piston=-PISTON_SET_POINT,
                                                  climb=True)),
        "slocum-dive": (slocum_model, steady_glide(slocum_model, glide_angle=GLIDE_ANGLE, speed=SLOCUM_SPEED)),
        "slocum-climb": (slocum_model, steady_glide(slocum_model, glide_angle=GLIDE_ANGLE, speed=SLOCUM_SPEED,
                                                    climb=True)),
    }


@pytest.fixture(scope="session")
def survey_flight(htauv_model):
    """``(plan, controllers, results)``: the survey plan (``examples/missions/survey.toml``) flown by the MPC
    and every baseline that flies plans, with the shipped settings and noise seed 0 (the README's example)."""
    from controller.kinds import plan_controllers
    from controller.missions.plan import load_plan
    from controller.missions.plan_flight import fly_plan
    from controller.settings import load_settings

    plan = load_plan(ROOT / "examples" / "missions" / "survey.toml")
    controllers = plan_controllers(htauv_model, plan, load_settings())
    return plan, controllers, fly_plan(controllers, seed=0)


@pytest.fixture(scope="session")
def example_run(tmp_path_factory) -> Callable[..., tuple[subprocess.CompletedProcess, Path]]:
    """``example_run(script, *args)``: ``(process, out)`` of ``python SCRIPT ARGS`` (``script`` relative to the
    repository, ``{out}`` in ``args`` a fresh folder, the working folder too), run at most once per session
    for the tests that check its output."""
    runs: dict[tuple[str, ...], tuple[subprocess.CompletedProcess, Path]] = {}

    def run(script: str, *args: str) -> tuple[subprocess.CompletedProcess, Path]:
        key = (script, *args)
        if key not in runs:
            out = tmp_path_factory.mktemp("example") / "out"
            cmd = [sys.executable, str(ROOT / script), *(a.replace("{out}", str(out)) for a in args)]
            runs[key] = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False,
                                       cwd=out.parent), out
        return runs[key]

    return run


@pytest.fixture(scope="session")
def core_settings():
    """The C core's settings over a short sawtooth (:func:`core_support.short_core_settings`)."""
    from core_support import short_core_settings

    return short_core_settings()


@pytest.fixture(scope="session")
def core_sawtooth_record(htauv_model, core_settings) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)``: the Python controller's loop over the core's short sawtooth, with noise and dropouts
    (:func:`core_support.recorded_loop`), for the C core to replay."""
    from core_support import recorded_loop

    return recorded_loop(htauv_model, core_settings)


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory) -> Callable[..., Path]:
    """``built_fmu(model, fmi_version, interface="both", step_size=...)``: the path of that FMU variant,
    built at most once per session (:func:`fmu_support.fmu_variant`)."""
    from fmu_support import fmu_variant  # FMPy and the FMU export only for the tests that ask

    return functools.partial(fmu_variant, tmp_path_factory)


@pytest.fixture(scope="session")
def built_controller_fmu(tmp_path_factory) -> Callable[..., Path]:
    """``built_controller_fmu(model, fmi_version, settings=None)``: the path of that controller FMU (default
    the core's settings with the one-step delay), built at most once per session
    (:func:`fmu_support.controller_fmu_variant`)."""
    from fmu_support import controller_fmu_variant

    return functools.partial(controller_fmu_variant, tmp_path_factory)


@pytest.fixture(scope="session")
def htauv_open_loop(htauv_model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, x0, U)`` of the HTAUV open-loop FMU checks (:func:`fmu_support.open_loop_case`)."""
    from fmu_support import open_loop_case

    return open_loop_case(htauv_model)
