"""Bad calls (check 5), FMU state round trips and independent instances (check 6).

Every bad call must return an error status (FMPy raises ``FMICallException`` with status 3), log a
message naming the problem through the logger callback, leave the process alive, and the instance
must still be freeable (and, after ``reset``, usable again).
"""

from __future__ import annotations

import ctypes
import math
import re
import struct

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_support import (
    DT,
    LogCapture,
    fmi2_callbacks,
    free,
    get_real,
    initialize,
    instance,
    open_instance,
    set_real,
    vrs,
)

FMI_ERROR = 3
N_STEPS = 60


@pytest.fixture(params=(2, 3), ids=("fmi2", "fmi3"))
def fmu_path(request, built_fmu, htauv_model):
    return built_fmu(htauv_model, request.param, "both")


@pytest.fixture
def cs(fmu_path):
    """A Co-Simulation instance in step mode, its log and the value references."""
    log = LogCapture()
    fmu = open_instance(fmu_path, "cs", log)
    initialize(fmu)
    yield fmu, log, vrs(fmu_path)
    free(fmu)


def do_step(fmu, t: float, h: float) -> None:
    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def expect_error(log: LogCapture, call, *args, match: str) -> None:
    """``call(*args)`` fails with an error status and logs an error matching ``match``."""
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == FMI_ERROR
    assert any(re.search(match, m) for m in log.errors()), log.errors()


def test_unknown_value_reference(cs):
    fmu, log, _ = cs
    expect_error(log, get_real, fmu, [9999], match=r"unknown value reference 9999 \(valid: 0 to \d+\)")


def test_unknown_value_reference_on_set_writes_nothing(cs):
    fmu, log, vr = cs
    before = get_real(fmu, [vr["delta_cmd"]])
    expect_error(log, set_real, fmu, [vr["delta_cmd"], 9999], [0.1, 0.0], match="unknown value reference 9999")
    fmu.reset()
    initialize(fmu)
    assert get_real(fmu, [vr["delta_cmd"]]).tolist() == before.tolist()


@pytest.mark.parametrize("name", ("delta_cmd", "piston_speed_cmd", "thrust_cmd"))
@pytest.mark.parametrize("value,text", ((math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf")))
def test_non_finite_input(cs, htauv_model, name, value, text):
    """Every input, the thrust command too, refuses a non-finite value (and the instance then stays in the
    error state until reset); a finite value out of the actuator's range is the model's to clip."""
    assert set(htauv_model.input_names) == {"delta_cmd", "piston_speed_cmd", "thrust_cmd"}
    fmu, log, vr = cs
    expect_error(log, set_real, fmu, [vr[name]], [value],
                 match=f"value reference {vr[name]} must be set to a finite number, got {text}")
    expect_error(log, do_step, fmu, 0.0, DT, match="error state")


def test_out_of_range_inputs_are_accepted_and_clipped_by_the_model(cs, htauv_model):
    """A command beyond an actuator's limit is stored as set, and the actuator goes only to its limit."""
    fmu, log, vr = cs
    m = htauv_model
    _, hi = m.input_bounds
    commands = 10.0 * hi  # every input ten times its upper limit
    set_real(fmu, [vr[n] for n in m.input_names], commands)
    for k in range(20):
        do_step(fmu, k * DT, DT)
    assert get_real(fmu, [vr[n] for n in m.input_names]).tolist() == commands.tolist()
    delta, thrust = get_real(fmu, [vr["delta"], vr["thrust"]])
    max_angle = m.actuator("delta_cmd").travel[1]
    assert delta == pytest.approx(max_angle, rel=1e-9) and delta <= max_angle
    # 10 s after the step: the lag's 2 N left of the ramp decays as exp(-t / 0.5 s), to 2e-8 N
    assert thrust == pytest.approx(m.actuator("thrust_cmd").travel[1], rel=1e-8)
    assert thrust <= m.actuator("thrust_cmd").travel[1]
    set_real(fmu, [vr["thrust_cmd"]], [-1e6])  # below the forward-only thrusters' zero
    for k in range(20, 40):
        do_step(fmu, k * DT, DT)
    thrust = get_real(fmu, [vr["thrust"]])[0]
    assert m.actuator("thrust_cmd").travel[0] <= thrust <= m.actuator("thrust_cmd").travel[0] + 1e-7  # N, as above
    assert log.errors() == []


@pytest.mark.parametrize("h,text", ((0.0, "0"), (-0.5, "-0.5"), (-1e-300, "-1e-300")))
def test_zero_or_negative_step(cs, h, text):
    fmu, log, _ = cs
    expect_error(log, do_step, fmu, 0.0, h, match=f"communicationStepSize must be a positive number, got {text}$")


def test_do_step_at_the_wrong_communication_point(cs):
    fmu, log, _ = cs
    do_step(fmu, 0.0, DT)
    # full precision in the message: the FMU's time is 0.5 exactly, the master claims 0.5 + 1e-6
    expect_error(log, do_step, fmu, 0.5 + 1e-6, DT,
                 match=r"currentCommunicationPoint = 0\.50000100000000003 s does not match the time of the FMU, "
                       r"0\.5 s")


def test_fixed_parameter_after_initialisation(cs):
    fmu, log, vr = cs
    set_real(fmu, [vr["hydrodynamics.KL"]], [280.0])  # tunable: allowed in step mode
    assert get_real(fmu, [vr["hydrodynamics.KL"]])[0] == 280.0
    expect_error(log, set_real, fmu, [vr["body.static_mass"]], [70.0],
                 match="fixed parameter body.static_mass .* cannot be set in step mode")


def test_parameter_outside_its_range(fmu_path):
    with instance(fmu_path, "cs") as (fmu, log):
        vr = vrs(fmu_path)
        expect_error(log, set_real, fmu, [vr["elevator.time_constant"]], [0.0],
                     match=r"parameter elevator.time_constant \(value reference \d+\) must be in \(0, 10\], got 0$")


def test_calculated_variables_cannot_be_set(cs):
    fmu, log, vr = cs
    expect_error(log, set_real, fmu, [vr["alpha"]], [0.1], match="output alpha .* is calculated")


def test_states_cannot_be_set_after_initialisation(cs):
    fmu, log, vr = cs
    expect_error(log, set_real, fmu, [vr["theta"]], [0.1], match="state theta .* only be set before")


def test_call_in_the_wrong_state(fmu_path):
    with instance(fmu_path, "cs") as (fmu, log):
        expect_error(log, do_step, fmu, 0.0, DT, match="DoStep: Illegal call sequence: not allowed in instantiated")
        # once in the error state, everything but reset/free is refused
        expect_error(log, fmu.exitInitializationMode, match="error state")
        fmu.reset()
        initialize(fmu)
        do_step(fmu, 0.0, DT)  # usable again after reset


def test_model_exchange_call_on_a_co_simulation_instance(cs, htauv_model):
    fmu, log, _ = cs
    nx = htauv_model.nx
    x = (ctypes.c_double * nx)()
    call = getattr(fmu.dll, "fmi2GetContinuousStates" if hasattr(fmu, "setupExperiment") else
                   "fmi3GetContinuousStates")
    call.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
    call.restype = ctypes.c_int
    assert call(fmu.component, x, nx) == FMI_ERROR
    assert any("not allowed in step mode" in m or "only allowed for Model Exchange" in m for m in log.errors())


def test_wrong_array_size(fmu_path, htauv_model):
    nx = htauv_model.nx
    with instance(fmu_path, "me") as (fmu, log):
        initialize(fmu)
        fmu.enterContinuousTimeMode()
        x = (ctypes.c_double * (nx - 1))()
        expect_error(log, fmu.getContinuousStates, x, nx - 1,
                     match=f"expected continuousStates of {nx} continuous states, got {nx - 1}")
        if hasattr(fmu, "getFloat64"):
            vr = vrs(fmu_path)
            expect_error(log, fmu.getFloat64, [vr["x"]], 2, match="expected nValues = nValueReferences = 1")


def test_wrong_token_is_refused_with_a_message(fmu_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(fmu_path)
    log = LogCapture()
    args = {"guid": "{00000000-0000-0000-0000-000000000000}", "unzipDirectory": extract(fmu_path),
            "modelIdentifier": "htauv", "instanceName": "bad"}
    if md.fmiVersion == "2.0":
        fmu = FMU2Slave(**args)
        cb = fmi2_callbacks(log)
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(callbacks=cb)
        fmu.freeLibrary()
    else:
        fmu = FMU3Slave(**args)
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(logMessage=lambda env, s, c, m: log.add(s, c, m))
        fmu.freeLibrary()
    assert any("expected" in m and md.guid in m for m in log.errors())


# --------------------------------------------------------------------------- state and instances
INPUT_NAMES = ("delta_cmd", "piston_speed_cmd", "thrust_cmd")
"""The inputs :func:`inputs` drives."""


def inputs(k: int) -> list[float]:
    """A varying input sequence over :data:`INPUT_NAMES` (rad, m/s, N)."""
    return [0.2 * math.sin(0.05 * k), 0.002 * math.cos(0.03 * k), 5.0 + 5.0 * math.sin(0.02 * k)]


def run(fmu, vr, k0: int, n: int, t0: float) -> np.ndarray:
    u_vr = [vr[n] for n in INPUT_NAMES]
    y_vr = [vr[n] for n in ("x", "z", "theta", "q", "alpha", "V", "d_p", "delta", "thrust", "P_propulsion",
                            "P_buoyancy", "E_total")]
    out = []
    for k in range(k0, k0 + n):
        set_real(fmu, u_vr, inputs(k))
        do_step(fmu, t0 + (k - k0) * DT, DT)
        out.append(get_real(fmu, y_vr))
    return np.array(out)


def test_state_round_trip_reproduces_the_run_exactly(cs, fmu_path):
    fmu, log, vr = cs
    run(fmu, vr, 0, N_STEPS, 0.0)
    t_mid = N_STEPS * DT
    state = fmu.getFMUState()
    first = run(fmu, vr, N_STEPS, N_STEPS, t_mid)
    fmu.setFMUState(state)
    again = run(fmu, vr, N_STEPS, N_STEPS, t_mid)
    assert np.array_equal(first, again)  # by construction: the same compiled FMU from the same state
    blob = fmu.serializeFMUState(state)
    fmu.freeFMUState(state)
    restored = fmu.deserializeFMUState(blob)
    fmu.setFMUState(restored)
    assert np.array_equal(first, run(fmu, vr, N_STEPS, N_STEPS, t_mid))  # the same FMU, state restored
    fmu.freeFMUState(restored)
    # the serialised state carries into a fresh instance of the same FMU
    other = open_instance(fmu_path, "cs", LogCapture(), name="other")
    try:
        initialize(other)
        s = other.deserializeFMUState(blob)
        other.setFMUState(s)
        other.freeFMUState(s)
        assert np.array_equal(first, run(other, vr, N_STEPS, N_STEPS, t_mid))  # the same C, the same state
    finally:
        free(other)
    assert log.errors() == []


def test_corrupt_serialized_state_is_refused(cs):
    fmu, log, _ = cs
    state = fmu.getFMUState()
    blob = bytearray(fmu.serializeFMUState(state))
    fmu.freeFMUState(state)
    blob[0] ^= 0xFF
    expect_error(log, fmu.deserializeFMUState, bytes(blob), match="not written by this FMU")
    fmu.reset()
    expect_error(log, fmu.deserializeFMUState, b"short", match="expected a serialized FMU state of")


def test_a_serialized_state_with_a_non_finite_input_is_refused(cs):
    """A serialized state carries the inputs and parameters: a non-finite one is refused as not written by
    this FMU (setting it directly would have been refused)."""
    fmu, log, vr = cs
    marker = 7.0625  # N: a thrust command no other value of the state has
    set_real(fmu, [vr["thrust_cmd"]], [marker])
    state = fmu.getFMUState()
    blob = bytes(fmu.serializeFMUState(state))
    fmu.freeFMUState(state)
    packed = struct.pack("=d", marker)
    assert blob.count(packed) == 1
    expect_error(log, fmu.deserializeFMUState, blob.replace(packed, struct.pack("=d", math.nan)),
                 match="not written by this FMU")


def test_instances_in_one_process_are_independent(fmu_path):
    vr = vrs(fmu_path)
    alone = []
    for offset in (0, 1000):
        fmu = open_instance(fmu_path, "cs", LogCapture(), name=f"alone{offset}")
        initialize(fmu)
        alone.append(run(fmu, vr, offset, N_STEPS, 0.0))
        free(fmu)
    a = open_instance(fmu_path, "cs", LogCapture(), name="a")
    b = open_instance(fmu_path, "cs", LogCapture(), name="b")
    try:
        initialize(a)
        initialize(b)
        set_real(b, [vr["hydrodynamics.KD0"]], [6.056])  # the preset's value: touches b only
        rows_a, rows_b = [], []
        for k in range(N_STEPS):  # interleaved
            rows_a.append(run(a, vr, k, 1, k * DT)[0])
            rows_b.append(run(b, vr, 1000 + k, 1, k * DT)[0])
        # bit-identical by construction: each instance runs the same C on its own data
        assert np.array_equal(np.array(rows_a), alone[0])
        assert np.array_equal(np.array(rows_b), alone[1])
        assert not np.array_equal(alone[0], alone[1])
    finally:
        free(a)
        free(b)


def test_model_exchange_state_round_trip(fmu_path, htauv_model):
    with instance(fmu_path, "me") as (fmu, log):
        initialize(fmu)
        fmu.enterContinuousTimeMode()
        nx = htauv_model.nx
        x = (ctypes.c_double * nx)()
        fmu.getContinuousStates(x, nx)
        x0 = list(x)
        state = fmu.getFMUState()
        x[2] = 0.3
        fmu.setContinuousStates(x, nx)
        dx1 = (ctypes.c_double * nx)()
        (fmu.getDerivatives if hasattr(fmu, "getDerivatives") else fmu.getContinuousStateDerivatives)(dx1, nx)
        fmu.setFMUState(state)
        fmu.getContinuousStates(x, nx)
        assert list(x) == x0
        fmu.freeFMUState(state)
        assert log.errors() == []


def test_step_past_the_stop_time(fmu_path):
    with instance(fmu_path, "cs") as (fmu, log):
        if hasattr(fmu, "setupExperiment"):
            fmu.setupExperiment(startTime=0.0, stopTime=1.0)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=0.0, stopTime=1.0)
        fmu.exitInitializationMode()
        do_step(fmu, 0.0, 1.0)
        expect_error(log, do_step, fmu, 1.0, 0.5, match=r"the step to 1\.5 s goes past stopTime = 1 s")
