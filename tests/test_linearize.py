"""Exact linearisation: Jacobians, linear vs nonlinear response, equilibrium check, ZOH."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from plant import GliderModel, LinearizationError, ParameterError
from plant.linearize import jacobian_function, linearize, linearize_trim
from plant.signals import PATH_STATES
from plant.simulate import simulate

JACOBIAN_RTOL = 1e-6
"""Issue 3, check 1: CasADi Jacobians vs central finite differences, relative to the largest entry."""

FD_STEP = 1e-5
"""Central-difference step, relative to max(1, |value|): truncation ~1e-10, round-off ~1e-11."""

RESPONSE_RTOL = 0.01
"""Issue 3, check 2: linear vs nonlinear small-step response, fraction of the response's peak."""

STEP_FRACTION = 1e-4
"""Issue 3, check 2: input step as a fraction of the actuator range (upper - lower limit): 0.005 deg of
elevator. The htauv's along-track response to the elevator nearly cancels (faster, on a steeper path), so
its second-order part, proportional to the step, is 3 % of it at 1e-3 and 0.3 % here."""

STEP_HORIZON = 60.0
"""Issue 3, check 2: length of the step response (s)."""

ZOH_TOL = 1e-9
"""Issue 3, check 4: |eig(Ad) - exp(lambda Ts)|."""

SAMPLE_TIME = 0.5


def _central_differences(fun, x0: np.ndarray) -> np.ndarray:
    """Central differences with one Richardson step, ``2 D(h/2) - D(h)``: the pitch damping at rest
    ``Kqq q|q|`` has a kink in its second derivative at q = 0, where a central difference is off by
    ``Kqq h``; the step halving removes that term and keeps the others at O(h^2)."""
    def central(j: int, h: float) -> np.ndarray:
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        return (fun(xp) - fun(xm)) / (2 * h)

    cols = []
    for j in range(x0.size):
        h = FD_STEP * max(1.0, abs(x0[j]))
        cols.append(2.0 * central(j, h / 2) - central(j, h))
    return np.column_stack(cols)


def _assert_jacobians(model: GliderModel, x0: np.ndarray, u0: np.ndarray, lin) -> None:
    pairs = {
        "A": (lin.A, _central_differences(lambda x: model.rhs(x, u0), x0)),
        "B": (lin.B, _central_differences(lambda u: model.rhs(x0, u), u0)),
        "C": (lin.C, _central_differences(lambda x: model.output(x, u0), x0)),
        "D": (lin.D, _central_differences(lambda u: model.output(x0, u), u0)),
    }
    for name, (exact, fd) in pairs.items():
        scale = max(np.abs(fd).max(), 1e-12)
        err = np.abs(exact - fd).max() / scale
        assert err < JACOBIAN_RTOL, f"{name}: relative error {err:.2e}"


@pytest.mark.parametrize("case", ["htauv-dive", "htauv-climb", "slocum-dive", "slocum-climb"])
def test_jacobians_match_central_differences_at_trim(glide_trims, case):
    model, trim = glide_trims[case]
    _assert_jacobians(model, trim.x, trim.u, linearize_trim(model, trim))


def test_jacobians_match_central_differences_off_equilibrium(htauv_model, glide_trims):
    _, trim = glide_trims["htauv-dive"]
    # An interior point with every rate non-zero but no limiter active (elevator error 0.02 rad
    # asks 0.1 rad/s, below the 0.1745 rad/s rate limit; piston far from its stroke ends).
    dx = {"theta": 0.03, "v1": -0.02, "v3": 0.01, "q": 0.02, "d_p": -0.004, "delta": -0.01, "thrust": 0.5}
    x0 = trim.x + np.array([dx.get(n, 0.0) for n in htauv_model.state_names])
    u0 = trim.u + np.array([0.01, 0.0005, 1.0])  # the thrust lags its command: a non-zero rate
    _assert_jacobians(htauv_model, x0, u0, linearize(htauv_model, x0, u0, affine=True))


def test_jacobian_function_is_built_once_per_model(htauv_model):
    assert jacobian_function(htauv_model) is jacobian_function(htauv_model)


def _step_response_errors(model: GliderModel, trim, input_name: str) -> dict[str, float]:
    """Largest |linear - nonlinear| of each responding output, as a fraction of its peak response."""
    lo, hi = model.input_bounds
    k = model.input_index(input_name)
    du = np.zeros(model.nu)
    du[k] = STEP_FRACTION * (hi[k] - lo[k])
    t = np.linspace(0.0, STEP_HORIZON, 241)
    base = simulate(model, trim.x, t, trim.u, stop_at_surface=False)
    step = simulate(model, trim.x, t, trim.u + du, stop_at_surface=False)
    nonlinear = step.y - base.y  # the base run removes the moving path x, z of the glide itself
    lin = linearize_trim(model, trim)
    linear = control.forced_response(lin.to_statespace(), T=t, U=np.outer(du, np.ones_like(t))).outputs.T
    errors = {}
    for j, name in enumerate(model.output_names):
        peak = np.abs(linear[:, j]).max()
        if peak < 1e-12:  # an output the step does not move (e.g. the piston under an elevator step)
            assert np.abs(nonlinear[:, j]).max() < 1e-10, name
            continue
        errors[name] = float(np.abs(linear[:, j] - nonlinear[:, j]).max() / peak)
    return errors


@pytest.mark.parametrize("case", ["htauv-dive", "htauv-climb"])
@pytest.mark.parametrize("input_name", ["delta_cmd", "piston_speed_cmd"])
def test_linear_step_response_matches_nonlinear(glide_trims, case, input_name):
    model, trim = glide_trims[case]
    errors = _step_response_errors(model, trim, input_name)
    assert {"theta", "q", "V", "z_dot"} <= set(errors)
    worst = max(errors, key=errors.get)
    assert errors[worst] < RESPONSE_RTOL, f"{worst}: {errors[worst]:.2%} of the response"


def test_non_equilibrium_point_is_refused(htauv_model, glide_trims):
    _, trim = glide_trims["htauv-dive"]
    x = trim.x.copy()
    x[htauv_model.state_index("q")] += 0.01
    with pytest.raises(LinearizationError, match=r"not an equilibrium: d(v1|v3|q|theta)/dt = .*affine=True"):
        linearize(htauv_model, x, trim.u)


def test_affine_form_keeps_the_drift(htauv_model, glide_trims):
    _, trim = glide_trims["htauv-dive"]
    x = trim.x.copy()
    x[htauv_model.state_index("q")] += 0.01
    lin = linearize(htauv_model, x, trim.u, affine=True)
    f = htauv_model.rhs(x, trim.u)
    f[[htauv_model.state_index(n) for n in PATH_STATES]] = 0.0  # the path's own motion and the energies spent
    np.testing.assert_allclose(lin.c, f, rtol=0, atol=1e-15)
    assert abs(lin.c[htauv_model.state_index("theta")] - 0.01) < 1e-15


def test_trim_linearisation_has_no_drift(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    assert np.all(linearize_trim(model, trim).c == 0.0)  # by construction: an equilibrium's drift is set to 0


def test_wrong_sizes_are_refused(htauv_model, glide_trims):
    _, trim = glide_trims["htauv-dive"]
    with pytest.raises(ParameterError, match="x0 must have 12 entries and u0 3. Got 7 and 3 instead"):
        linearize(htauv_model, trim.x[:7], trim.u)


def _matched_distance(a: np.ndarray, b: np.ndarray) -> float:
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


@pytest.mark.parametrize("case", ["htauv-dive", "htauv-climb", "slocum-dive"])
def test_zoh_eigenvalues_are_exp_of_continuous(glide_trims, case):
    model, trim = glide_trims[case]
    lin = linearize_trim(model, trim)
    disc = lin.discretize(SAMPLE_TIME)
    assert disc.dt == SAMPLE_TIME
    expected = np.exp(np.linalg.eigvals(lin.A) * SAMPLE_TIME)
    assert _matched_distance(np.linalg.eigvals(disc.A), expected) < ZOH_TOL


def test_zoh_matches_python_control(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    lin = linearize_trim(model, trim)
    disc = lin.discretize(SAMPLE_TIME)
    ref = control.sample_system(lin.to_statespace(), SAMPLE_TIME, method="zoh")
    np.testing.assert_allclose(disc.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(disc.B, ref.B, atol=1e-12)
    assert disc.to_statespace().dt == SAMPLE_TIME


def test_zoh_of_affine_model_discretises_the_drift(htauv_model, glide_trims):
    _, trim = glide_trims["htauv-dive"]
    x = trim.x.copy()
    x[htauv_model.state_index("q")] += 0.01
    lin = linearize(htauv_model, x, trim.u, affine=True)
    disc = lin.discretize(SAMPLE_TIME)
    # the drift is an extra constant input: its ZOH column equals B_d for a unit input along c
    drift = control.ss(lin.A, lin.c[:, None], np.eye(lin.A.shape[0]), 0)
    as_input = control.sample_system(drift, SAMPLE_TIME, method="zoh")
    np.testing.assert_allclose(disc.c, np.asarray(as_input.B).ravel(), atol=1e-12)


def test_discretize_refuses_bad_sample_times(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    lin = linearize_trim(model, trim)
    with pytest.raises(ParameterError, match="'dt' argument must be a positive number of seconds. Got -1"):
        lin.discretize(-1.0)
    with pytest.raises(LinearizationError, match="already discrete"):
        lin.discretize(SAMPLE_TIME).discretize(SAMPLE_TIME)


def test_statespace_carries_the_signal_names(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    sys = linearize_trim(model, trim).to_statespace()
    assert sys.state_labels == list(model.state_names)
    assert sys.input_labels == ["delta_cmd", "piston_speed_cmd", "thrust_cmd"]
    assert sys.output_labels == list(model.output_names)


def test_select_refuses_to_drop_a_coupled_state(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    lin = linearize_trim(model, trim)
    with pytest.raises(LinearizationError, match=r"cannot drop states \['d_p', 'thrust'\]: kept states depend on them"):
        lin.select(states=["theta", "v1", "v3", "q", "delta"], outputs=["theta"])
    with pytest.raises(ParameterError, match="unknown state 'pitch'"):
        lin.select(states=["pitch"])
