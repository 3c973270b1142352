"""Hydrodynamics consistent with CFD tables, smooth where the controller linearises, valid from rest and at
any angle (issue checks 1-3).

Check 1: a table synthesised from the model (viscous moment known, the Munk moment added as a CFD code sees
it) fits back within 0.5 % per coefficient and its glides match the generating set's to 1e-3.
Check 2: Jacobians finite at rest and at V = 1e-6 m/s; at delta = 0 the linearisation equals the one-sided
finite difference on the phase's side to 1e-6 relative.
Check 3 (forces): inside the fitted range the forces are eqs 56-58 to 1 %; bounded and shaped beyond.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant import GliderModel, load_params
from plant.hydro import lift_drag_moment
from plant.hydro.fit import fit_hydro
from plant.hydro.synth import steady_loads, table_from_model
from plant.linearize import jacobian_function, linearize, linearize_trim
from plant.params import replace_params
from plant.trim import steady_glide

COEFFICIENT_TOL = 0.005
"""Check 1: relative error of each fitted coefficient."""
GLIDE_TOL = 1e-3
"""Check 1: relative difference of speed and pitch of the glides of the fitted and the generating set."""
ONE_SIDED_TOL = 1e-6
"""Check 2: relative difference of the linearisation from the one-sided finite difference."""
FORCE_TOL = 0.01
"""Check 3: relative difference of the forces from eqs 56-58 inside the fitted range."""

# The seed's CFD grid (section 3), with the elevator angles of its figs 10-12 for the htauv.
SPEEDS = np.arange(0.25, 1.5 + 1e-9, 0.25)
ALPHAS = np.radians(np.arange(-12.0, 12.0 + 1e-9, 2.0))
DELTAS = np.radians([-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0])

# Generating sets with non-zero KL0 and KM0, so that a relative error means something for every coefficient.
GENERATING = {
    "htauv": replace_params(load_params("htauv"), hydrodynamics={"KL0": 3.0, "KM0": 2.0}),
    "slocum": replace_params(load_params("slocum"), hydrodynamics={"KL0": 1.5, "KM0": 1.0}),
}


def _grid(kind: str) -> tuple[np.ndarray, ...]:
    deltas = DELTAS if kind == "htauv" else np.zeros(1)
    return tuple(a.ravel() for a in np.meshgrid(SPEEDS, ALPHAS, deltas, indexing="ij"))


def _glide(model: GliderModel):
    if model.kind == "htauv":
        return steady_glide(model, piston=0.05, elevator=math.radians(10))
    return steady_glide(model, glide_angle=math.radians(25), net_buoyancy=0.05)


@pytest.mark.parametrize("kind", ["htauv", "slocum"])
def test_munk_round_trip(kind):
    """Check 1 for both presets."""
    params = GENERATING[kind]
    model = GliderModel(params)
    table = table_from_model(model, *_grid(kind), munk=True)
    fit = fit_hydro(table, params=params)
    truth = model.hydro_coefficients()
    for name, value in fit.coefficients.items():
        assert value == pytest.approx(truth[name], rel=COEFFICIENT_TOL), name
    fitted = GliderModel(fit.apply_to(params))
    a, b = _glide(model), _glide(fitted)
    assert b["V"] == pytest.approx(a["V"], rel=GLIDE_TOL) and b["theta"] == pytest.approx(a["theta"], rel=GLIDE_TOL)
    # kept, the Munk moment is counted twice: the fitted moment slope is off by m_f3 - m_f1
    kept = fit_hydro(table, params=params, munk="keep")
    munk = params.body.added_mass_z - params.body.added_mass_x
    assert kept.coefficients["KM"] - truth["KM"] == pytest.approx(munk, rel=0.05)
    assert fit.munk_mass == munk and "subtracted" in fit.to_toml()


def test_counting_the_munk_moment_twice_flips_the_htauv_static_stability():
    """With the htauv's 71 kg the hydrodynamic moment slope dM/dalpha = (KM + m_f3 - m_f1) V^2 changes sign."""
    params = load_params("htauv")
    model = GliderModel(params)
    table = table_from_model(model, *_grid("htauv"))
    munk = params.body.added_mass_z - params.body.added_mass_x
    right = fit_hydro(table, params=params).coefficients["KM"]
    twice = fit_hydro(table, params=params, munk="keep").coefficients["KM"]
    assert right + munk < 0 < twice + munk


def test_both_drag_forms_are_fitted_and_reported():
    params = replace_params(load_params("htauv"), elevator={"drag_form": "square", "KD_delta": 12.0})
    table = table_from_model(GliderModel(params), *_grid("htauv"))
    fit = fit_hydro(table, params=params)
    assert fit.drag_form == "square" and fit.units["KD_delta"] == "kg/m/rad^2"
    assert fit.coefficients["KD_delta"] == pytest.approx(12.0, rel=1e-9)
    assert fit.drag_r2["square"] == pytest.approx(1.0, abs=1e-12) and fit.drag_r2["abs"] < fit.drag_r2["square"]
    assert "abs" in fit.to_toml() and "square" in fit.to_toml()


# --- check 3: the forces ------------------------------------------------------------------------------------

def test_forces_inside_the_fitted_range_are_eqs_56_58(htauv_model):
    V, alpha, delta = _grid("htauv")
    loads = steady_loads(htauv_model, V, alpha, delta)
    k = {key: v for key, v in htauv_model.hydro_coefficients().items() if key not in ("stall_angle", "stall_width")}
    for got, want in zip((loads["L"], loads["D"], loads["M"]),
                         lift_drag_moment(V, alpha, delta, k, drag_form=htauv_model.drag_form)):
        scale = np.maximum(np.abs(want), 1e-3 * np.max(np.abs(want)))
        assert np.max(np.abs(got - want) / scale) <= FORCE_TOL


def test_forces_are_bounded_and_shaped_at_every_angle(htauv_model):
    alpha = np.radians(np.linspace(-179.5, 180.0, 720))
    CL, CD, CM = htauv_model.force_coefficients(alpha)
    k = htauv_model.hydro_coefficients()
    assert np.all(np.isfinite(CL + CD + CM))
    # bounded: by the attached law at the end of the blend, or the cross-flow force (sin^2 cos <= 0.385)
    end = k["stall_angle"] + k["stall_width"]
    assert np.max(np.abs(CL)) <= max(abs(k["KL0"]) + k["KL"] * end, 0.385 * k["KD90"]) and np.all(CD > 0)
    assert np.max(np.abs(CM)) <= max(abs(k["KM0"]) + abs(k["KM"]) * end, abs(k["KM90"]) + 0.5 * abs(k["KMsep"]))
    # lift and moment fall off past the stall angle: less than the linear law of eqs 56-58 gives there
    past = (np.abs(alpha) > k["stall_angle"]) & (np.abs(alpha) <= math.radians(45.0))
    assert np.all(np.abs(CL[past]) < k["KL"] * np.abs(alpha[past]))
    assert np.all(np.abs(CM[past]) < abs(k["KM"]) * np.abs(alpha[past]))
    # at 90 deg the force is cross-flow drag KD90 v3|v3| and the moment KM90 v3|v3|
    loads = steady_loads(htauv_model, 0.3, math.pi / 2)
    assert loads["D"] == pytest.approx(k["KD90"] * 0.09, rel=1e-12)
    assert loads["L"] == pytest.approx(0.0, abs=1e-12) and loads["M"] == pytest.approx(k["KM90"] * 0.09, rel=1e-12)


def test_the_separated_flow_leaves_out_KMsep_of_the_munk_moment(htauv_model):
    # past the blend the viscous moment is KM90 sin|sin| + KMsep sin cos, so that with the Munk moment
    # (m_f3 - m_f1) sin cos the potential share left is (m_f3 - m_f1 + KMsep); without KMsep (a file that
    # does not give it) the whole Munk moment acts there
    k = htauv_model.hydro_coefficients()
    b = htauv_model.params.body
    alpha = np.radians([35.0, 45.0, 60.0, 135.0, -50.0])
    s, c = np.sin(alpha), np.cos(alpha)
    _, _, CM = htauv_model.force_coefficients(alpha)
    assert np.allclose(CM, k["KM90"] * s * np.abs(s) + k["KMsep"] * s * c, rtol=1e-12, atol=0.0)
    assert -(b.added_mass_z - b.added_mass_x) < k["KMsep"] < 0.0
    full = GliderModel(replace_params(htauv_model.params, hydrodynamics={"KMsep": 0.0}))
    _, _, CM_full = full.force_coefficients(alpha)
    assert np.allclose(CM_full, k["KM90"] * s * np.abs(s), rtol=1e-12, atol=0.0)
    inside = np.radians(np.linspace(-19.0, 19.0, 39))  # attached flow: unchanged
    assert np.array_equal(htauv_model.force_coefficients(inside)[2], full.force_coefficients(inside)[2])


# --- check 2: smooth at rest, one-sided at delta = 0 ----------------------------------------------------------

@pytest.mark.parametrize("name, damping", [("htauv", "qV2"), ("htauv", "qV"), ("slocum", "qV2")])
def test_jacobians_are_finite_at_rest_and_near_it(name, damping):
    model = GliderModel(replace_params(load_params(name), hydrodynamics={"damping_form": damping}))
    jac = jacobian_function(model)
    rest = model.rest_state()
    u = np.zeros(model.nu)
    points = [rest]
    for angle in np.radians([0.0, 37.0, 90.0, 180.0, -120.0]):
        for q in (0.0, 0.05):
            x = rest.copy()
            x[model.state_index("v1")] = 1e-6 * math.cos(angle)
            x[model.state_index("v3")] = 1e-6 * math.sin(angle)
            x[model.state_index("q")] = q
            points.append(x)
    for x in points:
        for matrix in jac(x, u, model.p0)[:4]:
            assert np.all(np.isfinite(np.asarray(matrix))), x
    if damping == "qV":
        return  # its damping keeps a floor speed (plant.hydro.DAMPING_SPEED_FLOOR) at rest
    # at rest the hydrodynamics add nothing: the Jacobian is the still model's
    still = GliderModel(model.params, hydrodynamics=False)
    np.testing.assert_allclose(np.asarray(jac(rest, u, model.p0)[0]),
                               np.asarray(jacobian_function(still)(rest, u, model.p0)[0]), atol=1e-15)


def _one_sided(model, trim, side: int, h: float = 1e-6) -> np.ndarray:
    """Second-order one-sided finite difference of f in delta at the trim, on ``side``."""
    j = model.state_index("delta")

    def f(d: float) -> np.ndarray:
        x = trim.x.copy()
        x[j] = d
        return model.rhs(x, trim.u)

    return (-3 * f(0.0) + 4 * f(side * h) - f(2 * side * h)) / (2 * side * h)


@pytest.fixture(scope="module")
def abs_drag_model() -> GliderModel:
    """The htauv with the seed's elevator drag KD_delta |delta|, whose kink at zero the linearisation meets."""
    return GliderModel(replace_params(load_params("htauv"), elevator={"drag_form": "abs"}))


@pytest.mark.parametrize("climb", [False, True], ids=["dive", "climb"])
def test_linearisation_at_zero_elevator_is_one_sided_on_the_phase_side(abs_drag_model, climb):
    htauv_model = abs_drag_model
    trim = steady_glide(htauv_model, piston=-0.05 if climb else 0.05, climb=climb)
    assert trim["delta"] == 0.0
    side = -1 if climb else 1
    column = linearize_trim(htauv_model, trim).A[:, htauv_model.state_index("delta")]
    fd = _one_sided(htauv_model, trim, side)
    np.testing.assert_allclose(column, fd, rtol=ONE_SIDED_TOL, atol=ONE_SIDED_TOL * np.max(np.abs(fd)))
    # the dv1/d delta the issue measured: the mean of the two sides has the wrong sign for the phase
    iv1 = htauv_model.state_index("v1")
    mean = np.asarray(jacobian_function(htauv_model)(trim.x, trim.u, htauv_model.p0)[0])[
        iv1, htauv_model.state_index("delta")]
    assert np.sign(mean) != np.sign(column[iv1])
    # the side follows the net buoyancy's sign when not given, and can be given
    # bit-identical by construction: the same CasADi Jacobian evaluated at the same point
    assert np.array_equal(linearize(htauv_model, trim.x, trim.u).A, linearize_trim(htauv_model, trim).A)
    other = linearize(htauv_model, trim.x, trim.u, elevator_side=-side).A[:, htauv_model.state_index("delta")]
    np.testing.assert_allclose(other, _one_sided(htauv_model, trim, -side), rtol=ONE_SIDED_TOL,
                               atol=ONE_SIDED_TOL * np.max(np.abs(fd)))


def test_square_drag_is_smooth_at_zero_elevator():
    model = GliderModel(replace_params(load_params("htauv"), elevator={"drag_form": "square"}))
    trim = steady_glide(model, piston=0.05)
    column = linearize_trim(model, trim).A[:, model.state_index("delta")]
    for side in (1, -1):
        fd = _one_sided(model, trim, side)
        np.testing.assert_allclose(column, fd, rtol=ONE_SIDED_TOL, atol=ONE_SIDED_TOL * np.max(np.abs(fd)))


def test_qv_damping_equals_qv2_at_its_speed_and_damps_slow_flight_more():
    from controller.analysis.eigenmodes import modes

    qv = load_params("htauv")  # the preset's strip-theory form
    base = replace_params(qv, hydrodynamics={"damping_form": "qV2"})

    def pitch_damping(params, speed: float) -> float:
        model = GliderModel(params)
        lin = linearize_trim(model, steady_glide(model, speed=speed, elevator=0.0))
        return min(m.damping for m in modes(lin) if "pitch" in m.name)

    assert pitch_damping(qv, base.hydrodynamics.damping_speed) == pytest.approx(
        pitch_damping(base, base.hydrodynamics.damping_speed), rel=1e-4)
    # at a third of the damping speed the strip-theory form damps the pitch mode more than twice as much
    assert 2.0 * pitch_damping(base, 0.19) < pitch_damping(qv, 0.19)


def test_pitch_damping_at_rest_is_kqq_q_abs_q_smooth_at_zero_rate():
    from plant.hydro import damping_moment

    assert load_params("slocum").hydrodynamics.Kqq == 0.0  # the default: the earlier model's damping
    kqq = -30.0  # N m s^2/rad^2, the size the twin-hull geometry gives
    model = GliderModel(replace_params(load_params("htauv"), hydrodynamics={"Kqq": kqq, "damping_form": "qV2"}))
    k = model.hydro_coefficients()
    for q in (-0.2, 0.05, 0.3):
        assert damping_moment(q, 0.0, k, "qV2") == pytest.approx(kqq * q * abs(q), rel=1e-12)
    # at rest the moment is -Kqq q|q| whatever the form, and its derivative in q vanishes at q = 0
    x = model.rest_state()
    x[model.state_index("q")] = 0.1
    u = np.zeros(model.nu)
    F1, F3, M, _ = (float(v) for v in model.hydro_loads(x, u, model.p0))
    assert M == pytest.approx(kqq * 0.01, rel=1e-12) and F1 == F3 == 0.0
    jac = jacobian_function(model)
    still = GliderModel(model.params, hydrodynamics=False)
    np.testing.assert_allclose(np.asarray(jac(model.rest_state(), u, model.p0)[0]),
                               np.asarray(jacobian_function(still)(model.rest_state(), u, model.p0)[0]),
                               atol=1e-15)
