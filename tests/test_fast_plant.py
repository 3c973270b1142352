"""The fast sampled plant (RK4 of 5 ms, compiled) is as accurate as the default CVODES plant against a
tight reference, and the compiled step computes what the interpreted one does."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from plant.errors import SolverError
from plant.simulate import CasadiPlant, simulate
from plant.simulate.buffered import BufferedFunction
from plant.trim import steady_glide

FAST_STEP = 0.005
"""s: the RK4 step of the fast plant (100 steps per 0.5 s sample)."""
SAME_ARITHMETIC_TOL = 1e-12
"""Relative difference of the compiled and the interpreted RK4 step (the same operations)."""

needs_compiler = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                    reason="the compiled plant needs a C compiler")


COMMANDS = {"delta_cmd": lambda t: 0.3 * math.sin(t / 20) ** 2,      # rad
            "piston_speed_cmd": lambda t: 0.002 * math.sin(t / 60),   # m/s
            "thrust_cmd": lambda t: 5.0 * (1.0 + math.sin(t / 40))}  # N
"""The command of each input as a function of time (s)."""


def _inputs(model, t: np.ndarray) -> np.ndarray:
    """An input history that saturates the elevator rate, runs the piston both ways and the thrusters
    between zero and full thrust, shape (n - 1, nu)."""
    return np.array([[COMMANDS[name](tk) for name in model.input_names] for tk in t[:-1]])


def _run(plant: CasadiPlant, x0: np.ndarray, U: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    values = plant.reset(x0, 0.5)
    rows = [values.take(names)]
    for u in U:
        rows.append(plant.advance(u).take(names))
    return np.array(rows)


@pytest.fixture(scope="module")
def case(htauv_model):
    trim = steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05)
    t = np.arange(0.0, 300.5, 0.5)
    U = _inputs(htauv_model, t)
    reference = simulate(htauv_model, trim.x, t, U, rtol=1e-12, atol=1e-14)
    return trim, t, U, reference


@needs_compiler
def test_fast_plant_is_as_accurate_as_the_default_cvodes_plant(htauv_model, case):
    trim, _, U, reference = case
    names = htauv_model.output_names
    span = np.ptp(reference.y, axis=0)
    span[span == 0] = 1.0
    fast = _run(CasadiPlant(htauv_model, method="rk4", rk4_step=FAST_STEP, compiled=True), trim.x, U, names)
    default = _run(CasadiPlant(htauv_model), trim.x, U, names)
    fast_error = np.max(np.abs(fast - reference.y) / span)
    default_error = np.max(np.abs(default - reference.y) / span)
    assert fast_error <= default_error, (fast_error, default_error)


def _compiled_against_interpreted(model, case, rk4_step: float) -> float:
    """Largest relative state difference of the compiled and the interpreted RK4 plant over 50 s."""
    trim, _, U, _ = case
    names = model.state_names
    compiled = _run(CasadiPlant(model, method="rk4", rk4_step=rk4_step, compiled=True), trim.x, U[:100], names)
    interpreted = _run(CasadiPlant(model, method="rk4", rk4_step=rk4_step), trim.x, U[:100], names)
    scale = np.maximum(np.abs(interpreted), 1.0)
    return float(np.max(np.abs(compiled - interpreted) / scale))


@needs_compiler
def test_compiled_step_computes_what_the_interpreted_step_does(htauv_model, case):
    assert _compiled_against_interpreted(htauv_model, case, 0.05) < SAME_ARITHMETIC_TOL


def test_compiled_applies_to_rk4_only(htauv_model):
    from plant import ParameterError

    with pytest.raises(ParameterError, match="'compiled' argument applies to method 'rk4'"):
        CasadiPlant(htauv_model, compiled=True)


def test_buffered_function_reuses_its_arrays():
    import casadi as ca

    x = ca.SX.sym("x", 3)
    f = BufferedFunction(ca.Function("f", [x], [2 * x, ca.sum1(x)]))
    doubled, total = f([1.0, 2.0, 3.0])
    assert doubled.tolist() == [2.0, 4.0, 6.0] and total.tolist() == [6.0]
    again, _ = f(np.zeros(3))
    assert again is doubled and again.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="sparse"):
        BufferedFunction(ca.Function("g", [x], [ca.SX(ca.Sparsity.diag(3), 1)]))


def test_models_that_differ_in_values_only_share_one_compiled_map(htauv_model):
    from plant.model import GliderModel
    from plant.params import replace_params
    from plant.simulate.steps import compiled_step_map, structure_key

    other_values = GliderModel(replace_params(htauv_model.params, hydrodynamics={"KM": -100.0}))
    # the preset's damping form is 'qV': the other form changes the equations
    other_form = GliderModel(replace_params(htauv_model.params, hydrodynamics={"damping_form": "qV2"}))
    assert structure_key(other_values) == structure_key(htauv_model)
    assert structure_key(other_form) != structure_key(htauv_model)
    if shutil.which("cc") is not None or shutil.which("gcc") is not None:
        assert compiled_step_map(other_values, 0.5, 10) is compiled_step_map(htauv_model, 0.5, 10)


@needs_compiler
def test_compiling_writes_nothing_in_the_working_folder(htauv_model, tmp_path, monkeypatch):
    from plant.simulate.steps import compiled_step_map

    monkeypatch.chdir(tmp_path)
    compiled_step_map(htauv_model, 0.25, 7)  # a sample time and step count no other test compiles
    assert list(tmp_path.iterdir()) == []


@needs_compiler
def test_a_compiler_without_the_extra_flag_compiles_with_the_first_alone(htauv_model, case, monkeypatch):
    from plant.simulate import steps

    monkeypatch.setattr(steps, "JIT_FLAGS", ("-O2", "-fno-such-flag-anywhere"))
    # three steps a sample: a step count no other test compiles, so this one compiles anew
    assert _compiled_against_interpreted(htauv_model, case, 0.5 / 3) < SAME_ARITHMETIC_TOL


@needs_compiler
def test_a_failed_compilation_says_a_c_compiler_is_needed(htauv_model, monkeypatch):
    from plant.simulate import steps

    monkeypatch.setattr(steps, "JIT_FLAGS", ("-fno-such-flag-anywhere", "-fno-such-flag-either"))
    with pytest.raises(SolverError, match="a C compiler is needed for 'compiled'"):
        steps.compiled_step_map(htauv_model, 0.25, 11)
