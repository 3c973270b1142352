"""The PID baseline's tuning rule on its linear phase models: the loop is one state-space system, its
margins come from its frequency response, and the tuned gains do not move with round-off in the plant
(what a change of CPU, BLAS kernel or library patch release does to the phase models)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.signal

from controller.baselines import (
    CROSSOVER_GRID,
    MARGIN_SLACK,
    MIN_GAIN_MARGIN,
    PHASE_MARGIN,
    TI_OVER_TD,
    PidController,
    closed_loop_stable,
    elevator_plant,
    loop_margins,
    pid_loop,
    tune_pid,
)
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.modes.phases import Phase
from controller.mpc.phase_model import DiscreteModel, discrete_model
from plant.errors import SolverError

ROOT = Path(__file__).resolve().parents[1]

ROUND_OFF = 1e-12
"""Relative perturbation of every entry of the phase model's ``A`` and ``B``: far above the few eps by
which another BLAS kernel moves the exact Jacobians and their matrix exponential, far below any physical
change."""
GAIN_RTOL = 1e-6
"""The tuned gains, crossover and margins under that perturbation, relative to the unperturbed ones: a
different crossover on the grid moves them by 5 % or more (neighbouring grid points are 5.5 % apart)."""
LOOP_RTOL = 1e-10
"""The state-space loop against the documented transfer evaluated from the plant's own response."""
MARGIN_ATOL = math.radians(1e-3)
"""rad: the phase margin read from the interpolated frequency response against the phase of the loop
evaluated exactly at the tuned crossover (measured: 1e-5 deg)."""
GAIN_MARGIN_RTOL = 1e-5
"""The gain margin read from the interpolated frequency response against the polynomial method's
(measured: 1.2e-6, the phase crossover lying where the log grid is sparse), and against exact margins
(9e-7)."""
PERTURBATIONS = 4
"""Random sign patterns of the round-off perturbation per phase, each applied with both signs."""


@pytest.fixture(scope="module")
def phase_models(model, settings) -> dict[str, tuple[DiscreteModel, object]]:
    """``{"dive" | "climb" | "level": (phase model, the PID baseline's gains on it)}``: the first phase of
    each kind of the survey plan, as the PID baseline builds and tunes it."""
    plan = load_plan(ROOT / "examples" / "missions" / "survey.toml")
    pid = PidController(model, settings, PlanMission(model, plan, settings))
    models = {}
    for key, spec in pid.mission.phases.items():
        name = spec.phase.name.lower()
        if spec.phase in (Phase.DIVE, Phase.CLIMB, Phase.LEVEL) and name not in models:
            dm = discrete_model(model, spec.trim, settings.mpc.sample_time, spec.elevator_side)
            models[name] = (dm, pid.gains[key])
    assert sorted(models) == ["climb", "dive", "level"]
    return models


def _gain_vector(g) -> np.ndarray:
    return np.array([g.kp, g.ti, g.td, g.crossover, g.phase_margin, g.gain_margin])


def _perturbed(dm: DiscreteModel, seed: int, sign: float) -> DiscreteModel:
    rng = np.random.default_rng(seed)
    A = dm.A * (1.0 + sign * ROUND_OFF * rng.choice([-1.0, 1.0], size=dm.A.shape))
    B = dm.B * (1.0 + sign * ROUND_OFF * rng.choice([-1.0, 1.0], size=dm.B.shape))
    return replace(dm, A=A, B=B)


@pytest.mark.parametrize("phase", ["dive", "climb", "level"])
def test_tuned_gains_hold_against_round_off_in_the_plant(phase_models, phase):
    dm, gains = phase_models[phase]
    nominal = tune_pid(dm)
    # bit-identical by construction: the same phase model through the same code
    assert nominal == gains
    for seed in range(PERTURBATIONS):
        for sign in (1.0, -1.0):
            g = tune_pid(_perturbed(dm, seed, sign))
            np.testing.assert_allclose(_gain_vector(g), _gain_vector(nominal), rtol=GAIN_RTOL,
                                       err_msg=f"{phase}, seed {seed}, sign {sign:+}")


@pytest.mark.parametrize("phase", ["dive", "climb", "level"])
def test_tuned_gains_follow_the_documented_rule(phase_models, phase):
    dm, g = phase_models[phase]
    low, fraction, points = CROSSOVER_GRID
    grid = np.logspace(math.log10(low), math.log10(fraction * math.pi / dm.dt), points)
    assert np.min(np.abs(grid - g.crossover)) <= 1e-12 * g.crossover  # a grid point, exactly
    assert g.td == pytest.approx(1.0 / g.crossover, rel=1e-15)
    assert g.ti == pytest.approx(TI_OVER_TD * g.td, rel=1e-15)
    assert g.kp < 0  # a nose-down (positive) elevator lowers the pitch
    assert g.phase_margin >= PHASE_MARGIN - MARGIN_SLACK and g.gain_margin >= MIN_GAIN_MARGIN
    loop = pid_loop(elevator_plant(dm), g.kp, g.ti, g.td)
    z = np.exp(1j * g.crossover * dm.dt)
    at_crossover = complex(np.asarray(loop(z)).ravel()[0])
    assert abs(at_crossover) == pytest.approx(1.0, rel=1e-12)
    # the crossover is the only one: the margin over all of them is the phase there
    assert g.phase_margin == pytest.approx(math.pi + np.angle(at_crossover), abs=MARGIN_ATOL)
    assert closed_loop_stable(loop)


def test_the_loop_is_one_state_space_system_of_the_documented_transfer(phase_models):
    dm, g = phase_models["dive"]
    plant = elevator_plant(dm)
    loop = pid_loop(plant, g.kp, g.ti, g.td)
    assert loop.nstates == plant.nstates + 1 and loop.dt == dm.dt
    # no pole twice: the plant's and the integrator's
    np.testing.assert_allclose(np.sort_complex(loop.poles()), np.sort_complex(np.append(plant.poles(), 1.0)),
                               rtol=1e-12, atol=1e-12)
    for w in (0.05, 0.5, g.crossover, 3.0, 6.0):
        z = np.exp(1j * w * dm.dt)
        G = np.asarray(plant(z))
        expected = g.kp * ((1 + dm.dt / (g.ti * (z - 1))) * G[0, 0] + g.td * G[1, 0])
        assert complex(np.asarray(loop(z)).ravel()[0]) == pytest.approx(expected, rel=LOOP_RTOL)


def test_the_margins_agree_with_the_polynomial_method_on_the_tuned_loops(phase_models):
    for phase, (dm, g) in phase_models.items():
        loop = pid_loop(elevator_plant(dm), g.kp, g.ti, g.td)
        gm, pm, *_ = control.stability_margins(loop, method="poly")
        assert g.gain_margin == pytest.approx(gm, rel=GAIN_MARGIN_RTOL), phase
        assert g.phase_margin == pytest.approx(math.radians(pm), abs=MARGIN_ATOL), phase


@pytest.mark.parametrize("delay, gain_margin", [(1, 4.0), (2, 4.0)], ids=["at Nyquist", "at half Nyquist"])
def test_a_phase_crossover_is_found_inside_the_band_and_at_the_nyquist_frequency(delay, gain_margin):
    """``L(z) = 0.25 z^-delay``: one sample's delay reaches -180 deg at the Nyquist frequency itself (where
    the interpolated response ends), two samples' at half of it; the gain never reaches 1."""
    ts = 0.5
    num, den = [0.25], [1.0] + [0.0] * delay
    loop = control.ss(*scipy.signal.tf2ss(num, den), ts)
    gm, pm = loop_margins(loop)
    assert gm == pytest.approx(gain_margin, rel=GAIN_MARGIN_RTOL)
    assert pm == math.inf


@pytest.mark.parametrize("pole, stable", [(0.9, True), (1.0 - 1e-15, False), (1.0, False), (-1.0, False)])
def test_a_closed_loop_pole_on_the_unit_circle_to_round_off_is_not_stable(pole, stable):
    """A loop that leaves one mode alone (no output): the closed loop keeps the open loop's pole."""
    loop = control.ss([[pole]], [[1.0]], [[0.0]], [[0.0]], 0.5)
    assert closed_loop_stable(loop) is stable


def test_no_crossover_with_the_phase_margin_is_a_solver_error(phase_models):
    """Pitch as a double integrator above 1e-3 rad/s (a weak restoring moment, damping ratio 0.7) behind a
    slow servo: from the lowest crossover tried (1e-2 rad/s) up, the plant's phase is below -172 deg and the
    PID's lead (37 deg) cannot lift the margin to 60 deg."""
    dm, _ = phase_models["dive"]
    names = ("theta", "v1", "v3", "q", "delta")
    n = len(names)
    Ac = np.zeros((n, n))
    Ac[0, 3] = 1.0  # theta' = q
    Ac[3, 4] = 1.0  # q' = delta - 1e-6 theta - 1.4e-3 q
    Ac[3, 0], Ac[3, 3] = -1e-6, -1.4e-3
    Ac[4, 4] = -1.0  # a 1 s servo
    Ac[1, 1] = Ac[2, 2] = -1.0
    Bc = np.zeros((n, 1))
    Bc[4, 0] = 1.0
    Ad, Bd, *_ = scipy.signal.cont2discrete((Ac, Bc, np.eye(n), np.zeros((n, 1))), dm.dt)
    bare = DiscreteModel(states=names, inputs=("delta_cmd",), A=Ad, B=Bd, c=np.zeros(n), Bd=np.zeros((n, 2)),
                         x_trim=np.zeros(n), u_trim=np.zeros(1), dt=dm.dt)
    with pytest.raises(SolverError, match="no PID crossover gives a 60 deg phase margin and a 6 dB gain margin"):
        tune_pid(bare)
