"""controller.analysis: modes, controllability, transfer functions, loop margins, stability map."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from margin_support import stable_with_delays

from controller import analysis as an
from controller.analysis.tolerances import spectral_scale
from plant import LinearizationError, ParameterError
from plant.linearize import linearize_trim
from plant.trim import steady_glide

LQR_PHASE_MARGIN_DEG = 60.0
"""Issue 3, check 5: guaranteed phase margin of a continuous-time LQR with diagonal R."""

MARGIN_RTOL = 1e-9
"""Margins from analysis vs control.stability_margins on an independently built loop."""

EIG_RTOL = 1e-9
"""An eigenvalue against its reference computed another way, relative to the spectral scale of ``A``
(both are exact to a few eps times that scale)."""


TF_POLE_RTOL = 1e-6
"""A transfer function's pole (a polynomial root: ~sqrt(eps) relative for a repeated one) against the
eigenvalues of ``A``, relative to the spectral scale."""


def _on_unit_circle(z: np.ndarray, A: np.ndarray, dt: float) -> np.ndarray:
    """Which discrete eigenvalues do not decay, to the analysis's own tolerance."""
    return np.abs(z) >= 1.0 - an.ZERO_EIG_RTOL * spectral_scale(A, dt) * dt


def _is_zero(lam: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Which eigenvalues are zero to the analysis's own tolerance (relative to the spectral scale of ``A``)."""
    return np.abs(lam) <= an.ZERO_EIG_RTOL * spectral_scale(A)


@pytest.fixture(scope="module")
def dive(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    return linearize_trim(model, trim)


# ----------------------------------------------------------------- modes
GLIDE_INPUTS = ("delta_cmd", "piston_speed_cmd")
"""The inputs of a glide: the thrusters are off (zero thrust)."""


def test_htauv_dive_modes_are_named(dive):
    names = [m.name for m in an.modes(dive)]
    # the thrust lag (time constant 0.5 s of the preset) is a mode of its own; the energy accumulators are none
    assert names == ["elevator servo", "thruster lag", "short-period-like pitch oscillation", "pitch subsidence",
                     "phugoid-like speed/glide-path subsidence", "along-track position (path integrator)",
                     "depth offset (path integrator)", "piston integrator"]
    lag = next(m for m in an.modes(dive) if m.name == "thruster lag")
    assert lag.eigenvalue == pytest.approx(-2.0) and lag.dominant == ("thrust",)


def test_energy_accumulators_are_no_part_of_the_dynamics(dive):
    assert set(an.ACCUMULATOR_STATES) <= set(dive.state_names)
    dyn = an.vehicle_dynamics(dive)
    assert dyn.state_names == ("x", "z", "theta", "v1", "v3", "q", "d_p", "delta", "thrust")
    assert not any(n.startswith("E_") for n in dyn.output_names)
    # they only add zero eigenvalues: the full A has three more, all zero
    full, kept = np.linalg.eigvals(dive.A), np.linalg.eigvals(dyn.A)
    assert full.size == kept.size + 3
    assert np.sum(_is_zero(full, dive.A)) == np.sum(_is_zero(kept, dyn.A)) + 3
    for m in an.modes(dive):
        assert not set(m.participation) & set(an.ACCUMULATOR_STATES)
    assert an.controllability(dive).n == 9 and an.vehicle_dynamics(dyn) is dyn


@pytest.mark.parametrize("case", ["htauv-dive", "htauv-climb", "slocum-dive", "slocum-climb"])
def test_modes_cover_every_eigenvalue_and_agree_with_control_damp(glide_trims, case):
    model, trim = glide_trims[case]
    lin = linearize_trim(model, trim)
    ms = an.modes(lin)
    listed = []
    for m in ms:
        listed += [m.eigenvalue, m.eigenvalue.conjugate()] if m.oscillatory else [m.eigenvalue]
        assert sum(m.participation.values()) == pytest.approx(1.0, abs=1e-12)
    A = an.vehicle_dynamics(lin).A
    eigs = np.linalg.eigvals(A)  # every eigenvalue but the accumulators' zeros
    assert len(listed) == eigs.size == lin.A.shape[0] - sum(n in an.ACCUMULATOR_STATES for n in lin.state_names)
    for lam in eigs:  # a mode's eigenvalue is without round-off: within the zero tolerance of the computed one
        assert min(abs(lam - np.array(listed))) <= an.ZERO_EIG_RTOL * spectral_scale(A)
    with np.errstate(invalid="ignore"):  # zeta of the zero eigenvalues is 0/0
        wn, zeta, poles = control.damp(an.vehicle_dynamics(lin).to_statespace(), doprint=False)
    for m in ms:
        if m.natural_frequency > 0:
            k = int(np.argmin(abs(poles - m.eigenvalue)))
            assert m.natural_frequency == pytest.approx(wn[k], rel=1e-9)
            assert m.damping == pytest.approx(zeta[k], rel=1e-9)
    pitch = [m for m in ms if m.name == "short-period-like pitch oscillation"]
    assert len(pitch) == 1 and pitch[0].oscillatory and {"theta", "q"} <= set(pitch[0].dominant)
    assert any(m.name.startswith("phugoid-like") and m.dominant[0] == "v1" for m in ms)


def test_modes_of_discrete_model_map_back_to_the_s_plane(dive):
    # a mode's eigenvalue is exactly 0 when zero to the tolerance (clean_eigenvalue): `!= 0` is that decision
    cont = sorted((m.eigenvalue for m in an.modes(dive) if m.eigenvalue != 0), key=abs)
    disc = sorted((m.eigenvalue for m in an.modes(dive.discretize(0.5)) if m.eigenvalue != 0), key=abs)
    np.testing.assert_allclose(disc, cont, rtol=0, atol=EIG_RTOL * spectral_scale(dive.A))


def test_least_damped_ignores_structural_zeros(dive):
    lam = an.least_damped(dive)
    pitch = next(m for m in an.modes(dive) if m.name == "short-period-like pitch oscillation")
    assert lam == pytest.approx(pitch.eigenvalue, abs=EIG_RTOL * spectral_scale(dive.A))
    assert set(an.dynamic_states(dive)) == {"theta", "v1", "v3", "q", "delta", "thrust"}  # the thrust drives v1


# ----------------------------------------------------- controllability
def test_controllability_per_actuator(dive):
    elevator = an.controllability(dive, ["delta_cmd"])
    piston = an.controllability(dive, ["piston_speed_cmd"])
    thrust = an.controllability(dive, ["thrust_cmd"])
    glide = an.controllability(dive, GLIDE_INPUTS)
    every = an.controllability(dive)
    # nine states (the energy accumulators are no part of the dynamics); one input never reaches both x and z
    assert (elevator.rank, piston.rank, thrust.rank, glide.rank, every.rank) == (6, 6, 6, 8, 9)
    assert every.full and every.missing == [] and every.sigma_min > 0 and every.lost == ()
    # the elevator cannot move the piston nor the thrust; the piston cannot move the elevator servo
    eig_tol = EIG_RTOL * spectral_scale(dive.A)
    assert [m["states"] for m in elevator.missing] == [("thrust",), ("d_p",)]  # in the order of the modes
    assert [m["eigenvalue"] for m in elevator.missing] == pytest.approx([-2.0, 0.0], abs=eig_tol)
    assert any(m["states"] == ("delta",) and m["eigenvalue"] == pytest.approx(-5.0, abs=eig_tol)
               for m in piston.missing)
    assert np.isfinite(elevator.condition) and elevator.condition >= 1.0
    # the named modes lost; the path position only as a combination of along-track and depth
    assert elevator.lost_names == ("thruster lag", "piston integrator")
    assert [(k, [m.name for m in opts]) for k, opts in elevator.lost_either] == [
        (1, ["along-track position (path integrator)", "depth offset (path integrator)"])]
    assert glide.lost_names == ("thruster lag",) and glide.lost_either == ()
    assert thrust.lost_names == ("elevator servo", "piston integrator")
    assert piston.lost_names == ("elevator servo", "thruster lag")
    assert elevator.lost_text() == ("thruster lag, piston integrator and 1 of (along-track position (path "
                                    "integrator), depth offset (path integrator))")


def test_observability_default_and_chosen_outputs(dive):
    default = an.observability(dive)
    assert default.signals == an.DEFAULT_MEASURED
    assert default.rank == 8 and [m["states"] for m in default.missing] == [("x",)]  # 9 states, thrust seen in V
    assert default.lost_names == ("along-track position (path integrator)",)
    with_x = an.observability(dive, ("x", "theta", "q", "z", "V"))
    assert with_x.full
    with pytest.raises(ParameterError, match="unknown output 'depth'; expected one of: x, z, theta"):
        an.observability(dive, ("depth",))


# --------------------------------------------------- transfer functions
def _frequency_response(lin, u: str, y: str, w: float) -> complex:
    i, o = lin.input_names.index(u), lin.output_names.index(y)
    n = lin.A.shape[0]
    return complex(lin.C[o] @ np.linalg.solve(1j * w * np.eye(n) - lin.A, lin.B[:, i]) + lin.D[o, i])


@pytest.mark.parametrize("case", ["htauv-dive", "slocum-dive"])
def test_standard_transfer_functions_match_the_state_space_model(glide_trims, case):
    model, trim = glide_trims[case]
    lin = linearize_trim(model, trim)
    tfs = an.standard_transfer_functions(lin)
    pitch, buoy = an.pitch_input(lin), an.buoyancy_input(lin)
    assert list(tfs) == [f"{pitch}->theta", f"{buoy}->theta", f"{buoy}->z_dot"]
    eigs = np.linalg.eigvals(lin.A)
    for name, tf in tfs.items():
        u, y = name.split("->")
        for w in (1e-3, 0.05, 0.7, 3.0, 20.0):
            assert tf(1j * w) == pytest.approx(_frequency_response(lin, u, y, w), rel=1e-8)
        for p in control.poles(tf):
            assert min(abs(p - eigs)) <= TF_POLE_RTOL * spectral_scale(lin.A)
        data = an.bode_data(tf, np.array([0.1, 1.0]))
        ref = control.frequency_response(tf, np.array([0.1, 1.0]))
        np.testing.assert_allclose(data["magnitude"], np.asarray(ref.magnitude).ravel(), rtol=1e-12)


def test_elevator_to_pitch_is_stable_with_negative_dc_gain(dive):
    tf = an.transfer_function(dive, "delta_cmd", "theta")
    pz = an.pole_zero(tf)
    assert np.all(pz["poles"].real < 0)
    # trailing edge down pitches nose down: negative static gain, equal to -C A^-1 B of the reduced model
    assert pz["dc_gain"].real == pytest.approx(control.dcgain(tf), rel=1e-12)
    assert pz["dc_gain"].real < 0


def test_piston_transfer_functions_integrate(dive):
    for y in ("theta", "z_dot"):
        poles = control.poles(an.transfer_function(dive, "piston_speed_cmd", y))
        assert np.sum(_is_zero(poles, dive.A)) == 1  # the piston position integrates its speed


def test_slocum_has_no_elevator_so_the_slider_takes_its_role(glide_trims):
    model, trim = glide_trims["slocum-dive"]
    lin = linearize_trim(model, trim)
    assert an.pitch_input(lin) == "slider_speed_cmd" and an.buoyancy_input(lin) == "ballast_rate_cmd"
    with pytest.raises(ParameterError, match="no pitch-actuator input: expected one of delta_cmd"):
        an.pitch_input(lin.select(inputs=["ballast_rate_cmd"]))


# ----------------------------------------------------------------- margins
def _independent_loop(lin, K, states, inputs, broken: str) -> control.StateSpace:
    """The same loop through control.interconnect: plant with state outputs, static gain -K."""
    st, ins = list(states), list(inputs)
    idx = [lin.state_names.index(n) for n in st]
    iu = [lin.input_names.index(u) for u in ins]
    plant = control.ss(lin.A[np.ix_(idx, idx)], lin.B[np.ix_(idx, iu)], np.eye(len(st)), 0,
                       inputs=ins, outputs=st, name="plant")
    gain = control.ss([], [], [], -K, inputs=st, outputs=[f"{u}_fb" for u in ins], name="gain")
    others = [u for u in ins if u != broken]
    closed = control.interconnect(
        [plant, gain], connections=[[f"gain.{n}", f"plant.{n}"] for n in st]
        + [[f"plant.{u}", f"gain.{u}_fb"] for u in others],
        inplist=[f"plant.{broken}"], outlist=[f"gain.{broken}_fb"], inputs=["w"], outputs=["y"])
    return -closed  # the loop transfer of u = -L u


@pytest.mark.parametrize("case", ["htauv-dive", "htauv-climb", "slocum-dive", "slocum-climb"])
def test_lqr_margins_equal_control_stability_margins(glide_trims, case):
    model, trim = glide_trims[case]
    lin = linearize_trim(model, trim)
    design = an.design_lqr(lin)
    assert np.count_nonzero(design.R - np.diag(np.diag(design.R))) == 0  # diagonal R, built so: exact zeros
    broken = an.pitch_input(lin)
    margins = an.loop_margins(lin, design.K, broken, states=design.states, inputs=design.inputs)
    gm, pm, sm, _, wgc, _ = control.stability_margins(
        _independent_loop(lin, design.K, design.states, design.inputs, broken))
    assert margins.phase_margin_deg == pytest.approx(pm, rel=MARGIN_RTOL)
    assert margins.gain_crossover == pytest.approx(wgc, rel=MARGIN_RTOL)
    assert margins.gain_margin == pytest.approx(gm, rel=MARGIN_RTOL)  # inf (no phase crossover) equals inf
    assert margins.stability_margin == pytest.approx(sm, rel=MARGIN_RTOL)
    assert margins.phase_margin_deg >= LQR_PHASE_MARGIN_DEG
    assert margins.closed_loop_stable
    # LQR return difference |1 + L| >= 1 (diagonal R): |S| never exceeds 1
    assert margins.sensitivity_peak <= 1.0 + 1e-9


@pytest.mark.parametrize("weights", [(1.0, 1.0), (0.01, 1.0), (100.0, 0.01)])
def test_lqr_phase_margin_holds_for_other_diagonal_weights(dive, weights):
    r_elevator, r_piston = weights
    base = an.design_lqr(dive)
    design = an.design_lqr(dive, R=np.diag(np.diag(base.R) * np.array([r_elevator, r_piston])))
    margins = an.loop_margins(dive, design.K, "delta_cmd", states=design.states, inputs=design.inputs)
    assert margins.phase_margin_deg >= LQR_PHASE_MARGIN_DEG


def test_delay_margin_is_the_delay_that_destabilises(dive):
    design = an.design_lqr(dive)
    L = an.broken_loop(dive, design.K, "delta_cmd", states=design.states, inputs=design.inputs)
    dm = an.loop_margins(dive, design.K, states=design.states, inputs=design.inputs).delay_margin_s
    assert 0 < dm < math.inf
    assert stable_with_delays(L, dm) == [True, False]


@pytest.mark.parametrize("poles", [
    [-0.15 + 0.9j, -0.15 - 0.9j, -0.6, -0.3, -0.1, -6.0],  # placed, lightly damped: |S| peaks at DC
    [-0.3 + 1.2j, -0.3 - 1.2j, -0.8, -0.4, -0.1, -5.5],
])
def test_sensitivity_peak_matches_a_dense_frequency_sweep(dive, poles):
    design = an.design_lqr(dive)
    # the six states the glide inputs place (the thrust lag is out of their reach, and stays at zero)
    states = tuple(n for n in design.states if n != "thrust")
    idx = [dive.state_names.index(n) for n in states]
    iu = [dive.input_names.index(u) for u in design.inputs]
    K = control.place(dive.A[np.ix_(idx, idx)], dive.B[np.ix_(idx, iu)], poles)
    m = an.loop_margins(dive, K, states=states, inputs=design.inputs)
    L = an.broken_loop(dive, K, states=states, inputs=design.inputs)
    w = np.concatenate([[0.0], np.logspace(-6, 3, 100_000)])
    S = 1.0 / (1.0 + np.asarray(L(1j * w)).ravel())
    assert m.sensitivity_peak == pytest.approx(np.abs(S).max(), rel=1e-6)
    assert m.sensitivity_peak > 1.0 and m.closed_loop_stable
    # a gain with finite gain and stability margins: the reported ones are python-control's
    gm, pm, sm, wpc, _, _ = control.stability_margins(
        _independent_loop(dive, K, states, design.inputs, "delta_cmd"))
    assert np.isfinite(gm) and np.isfinite(m.gain_margin_db)
    for ours, ref in ((m.gain_margin, gm), (m.phase_margin_deg, pm), (m.stability_margin, sm),
                      (m.phase_crossover, wpc)):
        assert ours == pytest.approx(ref, rel=1e-7, abs=1e-12)
    if np.isfinite(m.stability_margin):
        assert m.sensitivity_peak >= 1.0 / m.stability_margin - 1e-12


def _largest_loop_gain(L: control.StateSpace, dt: float) -> float:
    """Largest ``|L(e^{jwT})|`` of a discrete state-space loop on a fine grid up to the Nyquist frequency."""
    w = np.logspace(-5, math.log10(math.pi / dt), 4000)
    return float(np.max(np.abs(np.squeeze(L(np.exp(1j * w * dt))))))


def test_any_state_feedback_gain_full_state_and_discrete(dive):
    # a full-state gain (2 x 9 over the glide inputs and the vehicle's states, zeros on x and z), as an MPC's
    # unconstrained equivalent gain would be
    design = an.design_lqr(dive)
    assert design.inputs == GLIDE_INPUTS  # in a glide the thrusters are off
    K = np.zeros((2, 9))
    for j, n in enumerate(design.states):
        K[:, dive.state_names.index(n)] = design.K[:, j]
    full = an.loop_margins(dive, K)
    reduced = an.loop_margins(dive, design.K, states=design.states, inputs=design.inputs)
    assert full.phase_margin_deg == pytest.approx(reduced.phase_margin_deg, rel=1e-9)
    # a discrete-time gain on the ZOH model gives a discrete loop
    disc = dive.discretize(0.5)
    idx = [dive.state_names.index(n) for n in design.states]
    iu = [dive.input_names.index(u) for u in design.inputs]
    Kd, _, _ = control.dlqr(disc.A[np.ix_(idx, idx)], disc.B[np.ix_(idx, iu)], design.Q, design.R)
    m = an.loop_margins(disc, Kd, states=design.states, inputs=design.inputs)
    L = an.broken_loop(disc, Kd, states=design.states, inputs=design.inputs)
    assert L.dt == 0.5
    # python-control's margins convert the loop to a transfer function, whose polynomials are ill-conditioned
    # here: they report crossovers near 0.05 rad/s where the state-space loop's gain is 0.49. The loop's own
    # response on a fine grid stays below 1, so there is no gain crossover
    assert _largest_loop_gain(L, 0.5) < 0.9
    assert m.phase_margin_deg == math.inf and math.isnan(m.gain_crossover)
    assert m.closed_loop_stable and m.phase_margin_deg > 0


def test_discrete_gain_with_controller_memory_as_an_mpc_with_move_penalty(dive):
    """A dlqr on (dx, u_prev) with a move penalty: the loop includes the controller's memory."""
    design = an.design_lqr(dive)
    disc = dive.discretize(0.5)
    st, ins = list(design.states), list(design.inputs)
    idx, iu = [dive.state_names.index(n) for n in st], [dive.input_names.index(u) for u in ins]
    A, B = disc.A[np.ix_(idx, idx)], disc.B[np.ix_(idx, iu)]
    n, nu = len(st), len(ins)  # 7 states (the thrust among them) and the 2 glide inputs
    assert (n, nu) == (7, 2)
    S = np.diag(np.diag(design.R))  # move penalty (u - u_prev)' S (u - u_prev)
    R = design.R * np.diag([0.1, 1.0])
    Aa = np.block([[A, np.zeros((n, nu))], [np.zeros((nu, n + nu))]])
    Ba = np.vstack([B, np.eye(nu)])
    Qa = np.block([[design.Q, np.zeros((n, nu))], [np.zeros((nu, n)), S]])
    Na = np.vstack([np.zeros((n, nu)), -S])
    K, _, _ = control.dlqr(Aa, Ba, Qa, R + S, Na)
    cols = st + [f"{u}_prev" for u in ins]

    m = an.loop_margins(disc, K, "delta_cmd", states=cols, inputs=ins)
    poles = an.closed_loop_poles(disc, K, states=cols, inputs=ins)
    assert poles.size == 9 + nu and m.closed_loop_stable  # the vehicle's 9 states and the memory
    assert np.sum(_on_unit_circle(poles, disc.A, 0.5)) == 2  # only the two path states stay at z = 1

    # independently: discrete plant with state outputs + dynamic controller y = -Kx x - Kp p, p' = y
    Kx, Kp = K[:, :n], K[:, n:]
    plant = control.ss(A, B, np.eye(n), 0, 0.5, inputs=ins, outputs=st, name="plant")
    ctrl = control.ss(-Kp, -Kx, -Kp, -Kx, 0.5, inputs=st, outputs=[f"{u}_fb" for u in ins], name="ctrl")
    closed = control.interconnect(
        [plant, ctrl], connections=[[f"ctrl.{n}", f"plant.{n}"] for n in st]
        + [["plant.piston_speed_cmd", "ctrl.piston_speed_cmd_fb"]],
        inplist=["plant.delta_cmd"], outlist=["ctrl.delta_cmd_fb"], inputs=["w"], outputs=["y"])
    gm, _, sm, _, _, _ = control.stability_margins(-closed)
    # this loop gain stays below 1 (no crossover: infinite phase and delay margins), as the independent
    # loop's response on a fine grid shows (python-control's transfer-function search reports two
    # crossovers near 0.038 rad/s where the gain is 0.68: the margins drop them); the distance to -1
    # tells that both loops are the same
    assert _largest_loop_gain(-closed, 0.5) < 0.9
    assert m.phase_margin_deg == math.inf and m.delay_margin_s == math.inf
    assert 0.5 < sm < 1.0
    assert m.stability_margin == pytest.approx(sm, rel=1e-7)
    assert m.sensitivity_peak == pytest.approx(1.0 / sm, rel=1e-6)
    assert m.gain_margin == pytest.approx(gm)
    with pytest.raises(ParameterError, match="previous-input columns .* need a discrete-time model"):
        an.loop_margins(dive, K, states=cols, inputs=ins)
    with pytest.raises(ParameterError, match="unknown gain column 'pitch'; expected one of: x, z"):
        an.loop_margins(disc, K, states=["pitch"] + cols[1:], inputs=ins)


def test_closed_loop_poles_of_the_lqr(dive):
    design = an.design_lqr(dive)
    poles = an.closed_loop_poles(dive, design.K, states=design.states, inputs=design.inputs)
    # the design states' poles, plus the two path states that the feedback leaves at 0
    expected = np.concatenate([design.closed_loop_poles, [0.0, 0.0]])
    assert sorted(poles, key=lambda p: (p.real, p.imag)) == pytest.approx(
        sorted(expected, key=lambda p: (p.real, p.imag)), abs=EIG_RTOL * spectral_scale(dive.A))


def test_gain_errors_name_the_expected_shape(dive):
    # rows: the glide inputs; columns: the vehicle's nine states (no energy accumulators)
    with pytest.raises(ParameterError, match=r"gain K must have shape \(2, 9\).*Got \(2, 6\) instead"):
        an.loop_margins(dive, np.zeros((2, 6)))
    with pytest.raises(ParameterError, match="broken at an input of K: expected one of delta_cmd"):
        an.loop_margins(dive, np.zeros((1, 9)), "piston_speed_cmd", inputs=["delta_cmd"])
    with pytest.raises(ParameterError, match="gain K must be finite"):
        an.loop_margins(dive, np.full((2, 9), np.nan))
    with pytest.raises(ParameterError, match="unknown gain column 'E_hotel'; expected one of: x, z"):
        an.loop_margins(dive, np.zeros((2, 1)), states=["E_hotel"])
    with pytest.raises(ParameterError, match=r"'Q' weight must be a finite \(7, 7\) matrix"):
        an.design_lqr(dive, Q=np.eye(3))
    with pytest.raises(LinearizationError, match="needs a continuous-time model"):
        an.design_lqr(dive.discretize(0.5))


# ----------------------------------------------------------- stability map
def test_stability_map_marks_glides_that_do_not_exist(htauv_model):
    angles = np.radians([20.0, 25.0])
    speeds = np.array([0.3, 0.669307])
    fractions = []
    smap = an.stability_map(htauv_model, angles, speeds, progress=fractions.append)
    assert fractions[-1] == 1.0 and len(fractions) == 4
    assert not smap.feasible[0, 0] and "no steady dive" in smap.reasons[(0, 0)]
    assert smap.feasible[1, 1]
    trim = steady_glide(htauv_model, glide_angle=angles[1], speed=speeds[1])
    lin = linearize_trim(htauv_model, trim)
    lam = an.least_damped(lin)
    assert smap.eigenvalue[1, 1] == pytest.approx(lam, abs=EIG_RTOL * spectral_scale(lin.A))
    assert smap.pitch_trim[1, 1] == pytest.approx(trim["delta"], abs=1e-12)
    assert smap.damping[1, 1] == pytest.approx(-lam.real / abs(lam))
    data = smap.to_dict()
    assert data["feasible_points"] == int(smap.feasible.sum()) and data["damping"][0][0] is None


def test_zero_deflection_glides_have_the_elevator_at_zero(htauv_model):
    family = an.zero_deflection_glides(htauv_model, climb=True, n=3)
    assert family.glide_angles.size == 3 and np.all(np.diff(family.speeds) > 0)
    trim = steady_glide(htauv_model, piston=float(family.buoyancy_trim[1]), elevator=0.0, climb=True)
    assert abs(trim["zeta"]) == pytest.approx(family.glide_angles[1], abs=1e-12)
    assert np.all(family.buoyancy_trim < 0)  # climbing: buoyant piston
    with pytest.raises(ParameterError, match="'n' argument must be a positive integer. Got 0 instead"):
        an.zero_deflection_glides(htauv_model, n=0)


def test_slocum_zero_slider_glides(slocum_model):
    family = an.zero_deflection_glides(slocum_model, n=2)
    assert family.label == "sliding mass at 0" and family.glide_angles.size == 2
    assert np.all(family.damping > 0)


def test_analyze_glide_bundles_everything(glide_trims):
    model, trim = glide_trims["htauv-dive"]
    extra = an.design_lqr(linearize_trim(model, trim), R=[1.0, 1e6])
    result = an.analyze_glide(model, trim, gains={"custom": (extra.K, extra.states, extra.inputs)})
    assert set(result.margins) == {"lqr", "custom"}
    # each input alone, the glide's inputs, and all inputs with the thrusters
    assert [c.signals for c in result.controllability] == [("delta_cmd",), ("piston_speed_cmd",), ("thrust_cmd",),
                                                           ("delta_cmd", "piston_speed_cmd"),
                                                           ("delta_cmd", "piston_speed_cmd", "thrust_cmd")]
    assert result.inputs == GLIDE_INPUTS and all(result.authority.values())
    assert result.absent_loops == {} and result.absent_transfer_functions == {} and result.authority_notes() == []
    data = result.to_dict()
    # exact by construction: to_dict copies the float
    assert data["margins"]["lqr"]["phase_margin_deg"] == result.margins["lqr"].phase_margin_deg
    assert data["trim"]["climb"] is False
