"""Loop margins of the MPC's unconstrained equivalent gain, through controller.analysis."""

from __future__ import annotations

import control
import numpy as np
import pytest
from margin_support import grid_gain_margins

from controller import analysis as an
from controller import mpc
from controller.analysis.tolerances import spectral_scale
from plant.linearize import linearize_trim


@pytest.fixture(scope="module")
def controller(htauv_model):
    return mpc.MpcController(htauv_model)


def test_mpc_gain_loop_at_the_elevator(htauv_model, controller):
    # the gain acts on the cost states and the previous inputs (move penalty) of the phase's free inputs
    # (a glide holds the thrust at zero): u - u_s = -K xi
    for phase, spec in controller.mission.phases.items():
        inputs = spec.free_inputs
        assert inputs == ("delta_cmd", "piston_speed_cmd")
        cols = controller.phase_qp(phase).cost_states + tuple(f"{u}{an.PREVIOUS_SUFFIX}" for u in inputs)
        K = controller.unconstrained_gain(phase)
        assert K.shape == (len(inputs), len(cols))
        disc = linearize_trim(htauv_model, spec.trim).discretize(controller.sample_time)
        margins = an.loop_margins(disc, K, "delta_cmd", states=cols, inputs=inputs)
        L = an.broken_loop(disc, K, "delta_cmd", states=cols, inputs=inputs)
        _, pm, _, _, _, _ = control.stability_margins(L)
        assert margins.closed_loop_stable, phase
        assert margins.phase_margin_deg == pytest.approx(pm)
        # python-control's transfer-function search can report a phase crossing the state-space loop does not
        # have (ill-conditioned polynomials: the climb's at 0.86 rad/s, where L = -0.09 - 1.65j): the gain
        # margin is the one of the loop's own response
        grid = grid_gain_margins(L, controller.sample_time)
        if grid:
            assert margins.gain_margin == pytest.approx(min(grid, key=lambda g: abs(np.log(g))), rel=1e-3)
        else:
            assert margins.gain_margin == np.inf
        assert 0.0 < margins.phase_margin_deg < 180.0 and margins.delay_margin_s > controller.sample_time
        poles = an.closed_loop_poles(disc, K, states=cols, inputs=inputs)
        on_circle = np.abs(poles) >= 1.0 - an.ZERO_EIG_RTOL * spectral_scale(disc.A, disc.dt) * disc.dt
        assert np.sum(on_circle) == 2  # only the path states x, z stay on the unit circle
