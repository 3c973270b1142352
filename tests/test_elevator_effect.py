"""Acceptance check 5: the paper's elevator effect comes out of the model."""

from __future__ import annotations

import numpy as np
import pytest

from plant.elevator_study import format_table, run_study

DEFLECTIONS_DEG = (0.0, 5.0, 10.0)


@pytest.fixture(scope="module")
def runs(htauv_model):
    return run_study(htauv_model, piston=0.05, deflections_deg=DEFLECTIONS_DEG, duration=300.0)


@pytest.mark.parametrize("climb", [False, True], ids=["dive", "climb"])
def test_pitch_speed_depth_grow_with_deflection(runs, climb):
    phase = [r for r in runs if r.climb == climb]
    assert [round(abs(np.degrees(r.elevator))) for r in phase] == [0, 5, 10]
    # elevator sign: positive while diving, negative while surfacing
    assert all(r.elevator >= 0 for r in phase) if not climb else all(r.elevator <= 0 for r in phase)
    finals = [r.final() for r in phase]
    pitch = [abs(f["theta"]) for f in finals]
    speed = [f["V"] for f in finals]
    travel = [abs(f["depth_change"]) for f in finals]
    assert pitch[0] < pitch[1] < pitch[2]
    assert speed[0] < speed[1] < speed[2]
    assert travel[0] < travel[1] < travel[2]
    # the pitch sign matches the phase: nose down diving, nose up climbing
    assert all((f["theta"] > 0) == climb for f in finals)


MIRROR_TRANSIENT_REL = 2e-3


def test_dive_and_climb_mirror(runs):
    # The steady glides are exact mirror images. The transient is not quite: a CG below the CB
    # couples surge and pitch inertially (m_s q r_s3 in P1), which is even in the climb/dive
    # reflection while the rest is odd, so the depth travelled differs by ~0.1 %.
    dives = [r.final() for r in runs if not r.climb]
    climbs = [r.final() for r in runs if r.climb]
    for d, c in zip(dives, climbs):
        assert c["theta"] == pytest.approx(-d["theta"], rel=1e-6)
        assert c["V"] == pytest.approx(d["V"], rel=1e-6)
        assert c["depth_change"] == pytest.approx(-d["depth_change"], rel=MIRROR_TRANSIENT_REL)


def test_table_lists_every_run(runs):
    lines = format_table(runs).splitlines()
    assert len(lines) == 2 + len(runs)
    assert lines[2].split()[:2] == ["dive", "0.0"] and lines[-1].split()[:2] == ["climb", "-10.0"]
