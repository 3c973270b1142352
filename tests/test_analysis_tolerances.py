"""controller.analysis decides on computed numbers with tolerances relative to the problem's scale: its
decisions survive the round-off another CPU or BLAS kernel would bring, and a change of units."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from controller import analysis as an
from controller.analysis import tolerances as tol
from plant import SolverError
from plant.linearize import LinearModel, linearize_trim
from plant.trim import hover, steady_level

ROUND_OFF = 1e-15
"""Size of the perturbation that stands for another machine's round-off, relative to the largest entry of
each matrix (a few eps: what a change of BLAS kernel or CPU moves a Jacobian or an eigenvalue by)."""

SEEDS = (1, 2, 3)
"""Perturbations tried per case (numpy's PCG64 draws the same numbers on every platform)."""

UNIT_CHANGES = {"x": 1e-3, "z": 1e-3, "d_p": 1e3, "delta": 1e3, "thrust": 1e-3, "v3": 1e2, "r_p1": 1e3}
"""State unit changes of the unit test (m to km, m to mm, rad to mrad, N to kN, m/s to cm/s)."""


def _cases(htauv_model, slocum_model, glide_trims) -> dict[str, LinearModel]:
    trims = {"htauv-dive": glide_trims["htauv-dive"], "slocum-dive": glide_trims["slocum-dive"],
             "htauv-level": (htauv_model, steady_level(htauv_model, 30.0, 1.0)),
             "htauv-hover": (htauv_model, hover(htauv_model, 30.0)),
             "slocum-hover": (slocum_model, hover(slocum_model, 30.0))}
    return {name: an.vehicle_dynamics(linearize_trim(model, trim)) for name, (model, trim) in trims.items()}


@pytest.fixture(scope="module")
def cases(htauv_model, slocum_model, glide_trims) -> dict[str, LinearModel]:
    return _cases(htauv_model, slocum_model, glide_trims)


def _perturbed(lin: LinearModel, seed: int) -> LinearModel:
    """``lin`` with every computed entry of A, B, C moved by round-off. CasADi's structural zeros (entries of a
    Jacobian it never computes) stay exactly 0 on every machine; the entries it computes all move, those that
    are zero only in exact arithmetic (as the level trim's 2e-16) too."""
    rng = np.random.default_rng(seed)

    def move(M: np.ndarray) -> np.ndarray:
        return M + ROUND_OFF * float(np.max(np.abs(M))) * rng.standard_normal(M.shape) * (M != 0.0)

    return replace(lin, A=move(lin.A), B=move(lin.B), C=move(lin.C))


def _in_other_units(lin: LinearModel) -> LinearModel:
    """``lin`` with some states in other units: ``x' = T x``."""
    t = np.array([UNIT_CHANGES.get(n, 1.0) for n in lin.state_names])
    return replace(lin, A=lin.A * t[:, None] / t[None, :], B=lin.B * t[:, None], C=lin.C / t[None, :])


def _structure(lin: LinearModel) -> dict:
    """Every structural decision: mode kinds and names, ranks, lost modes, authority, responses."""
    out: dict = {"modes": [(m.name, m.oscillatory, m.eigenvalue == 0, m.eigenvalue.real == 0)
                           for m in an.modes(lin)],
                 "dynamic": an.dynamic_states(lin)}
    groups = [(u,) for u in lin.input_names] + [tuple(lin.input_names)]
    for group in groups:
        test = an.controllability(lin, group)
        out[group] = (test.rank, test.lost_names, [(k, [m.name for m in opts]) for k, opts in test.lost_either],
                      [m["count"] for m in test.missing])
    seen = an.observability(lin)
    out["observability"] = (seen.rank, seen.lost_names, [m["count"] for m in seen.missing])
    out["authority"] = {u: an.moves_vehicle(lin, u) for u in lin.input_names}
    out["responds"] = {(u, y): an.responds(lin, u, y) for u, y in an.standard_pairs(lin, lin.input_names)}
    return out


def _lqr(lin: LinearModel) -> tuple:
    """Whether an LQR exists (the refusal when not) and whether its loops are stable."""
    try:
        design = an.design_lqr(lin)
    except SolverError as exc:
        return ("refused", str(exc))
    loops = [an.loop_margins(lin, design.K, u, states=design.states, inputs=design.inputs).closed_loop_stable
             for u in design.inputs if an.moves_vehicle(lin, u)]
    return ("designed", loops)


@pytest.mark.parametrize("name", ["htauv-dive", "slocum-dive", "htauv-level", "htauv-hover", "slocum-hover"])
def test_decisions_survive_round_off(cases, name):
    lin = cases[name]
    reference, lqr = _structure(lin), _lqr(lin)
    for seed in SEEDS:
        moved = _perturbed(lin, seed)
        assert _structure(moved) == reference, seed
        assert _lqr(moved) == lqr, seed


@pytest.mark.parametrize("name", ["htauv-dive", "slocum-dive", "htauv-level", "htauv-hover", "slocum-hover"])
def test_structure_does_not_depend_on_the_units(cases, name):
    assert _structure(_in_other_units(cases[name])) == _structure(cases[name])


def test_the_slocum_hover_is_refused_before_the_riccati_solver(cases):
    """Without thrusters nothing reaches the surge drift at rest: a stabilisability matter, decided by the PBH
    test, whatever a Riccati solver would return (here a gain leaving a closed-loop pole at +4.5e-17 1/s)."""
    with pytest.raises(SolverError, match=r"cannot reach: surge drift \(no drag at rest\)"):
        an.design_lqr(cases["slocum-hover"])


def test_clean_eigenvalue_removes_only_round_off():
    scale = 5.0
    zero = tol.ZERO_EIG_RTOL * scale
    assert tol.clean_eigenvalue(4.5e-17 + 0j, scale) == 0j
    assert tol.clean_eigenvalue(complex(0.5 * zero, 0.657), scale) == 0.657j  # undamped pendulum
    assert tol.clean_eigenvalue(complex(-0.5, 1e-9), scale) == -0.5  # a real pair split by round-off
    assert tol.clean_eigenvalue(complex(-2.0 * zero, 0.0), scale) == -2.0 * zero  # a slow mode stays
    assert tol.clean_eigenvalue(complex(-0.9358, 0.6133), scale) == complex(-0.9358, 0.6133)
    assert not tol.decays(0.5 * zero, scale) and tol.decays(-2.0 * zero, scale)
    assert tol.is_stable(np.array([-1.0, -2.0 * zero]), None, scale)
    assert not tol.is_stable(np.array([-1.0, 4.5e-17]), None, scale)


def test_spectral_scale_is_that_of_the_balanced_matrix():
    A = np.array([[0.0, 1e4], [-1e-4, -1.0]])  # badly scaled: its balanced norm is of order 1
    assert tol.spectral_scale(A) == pytest.approx(np.linalg.norm(np.array([[0.0, 1.0], [-1.0, -1.0]]), 2), rel=0.5)
    assert tol.spectral_scale(np.zeros((3, 3))) == 0.0 and tol.spectral_scale(np.zeros((0, 0))) == 0.0
    assert tol.spectral_scale(np.eye(2) * (1.0 + 0.5 * 0.1), dt=0.1) == pytest.approx(0.5)
    assert math.isfinite(tol.spectral_scale(A, dt=0.5))


def test_structural_zeros_are_relative_to_the_matrix():
    M = np.array([[5.0, 2e-16], [0.0, -1.0]])
    assert tol.structural_zeros(M).tolist() == [[False, True], [True, False]]
    assert tol.structural_zeros(M * 1e-20).tolist() == [[False, True], [True, False]]
    assert tol.structural_zeros(np.zeros(2)).all()


def test_the_earlier_names_are_the_trim_analysis():
    assert an.GlideAnalysis is an.TrimAnalysis and an.analyze_glide is an.analyze_trim
