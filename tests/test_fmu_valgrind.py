"""Memory check (check 7): a small C driver instantiates, steps and frees the FMU under valgrind memcheck.

The driver (compiled here with warnings as errors against the FMI headers FMPy ships) loads the FMU's
shared library with dlopen and, for FMI 2.0 and 3.0: runs Co-Simulation (inputs, 200 steps, outputs,
FMU state get/serialise/deserialise/set/free, a bad call then reset), then Model Exchange (an explicit
Euler loop over the derivatives, a directional derivative), frees everything and closes the library.
Valgrind must report zero errors and no definitely lost bytes.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmu_support import vrs

from fmu.export import fmi_header_dir

DRIVER = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
#include "fmi3Functions.h"

#define CHECK(call) do { int s_ = (int)(call); \
    if (s_ > 1) { fprintf(stderr, "%s failed: %d\n", #call, s_); return 1; } } while (0)
#define SYM(type, name) type *name = (type *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                 fmi2String message, ...)
{
    (void)env; (void)category;
    if (status > fmi2Warning) fprintf(stderr, "[%s] %s\n", name, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)category;
    if (status > fmi3Warning) fprintf(stderr, "%s\n", message);
}

#define MAX_INPUTS 16

static int run2(void *lib, const char *token, unsigned int u_vr, unsigned int y_vr, size_t nx, size_t nu,
                const double *u0)
{
    fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
    fmi2ValueReference u[MAX_INPUTS], y = y_vr, bad = 99999;
    fmi2Real uv[MAX_INPUTS], yv = 0.0, x[64], dx[64], seed = 1.0, sens = 0.0;
    fmi2FMUstate state = NULL, copy = NULL;
    fmi2Byte *buffer;
    size_t size = 0, i;
    int k;
    fmi2EventInfo info;
    SYM(fmi2InstantiateTYPE, fmi2Instantiate)
    SYM(fmi2FreeInstanceTYPE, fmi2FreeInstance)
    SYM(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    SYM(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    SYM(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode)
    SYM(fmi2SetRealTYPE, fmi2SetReal)
    SYM(fmi2GetRealTYPE, fmi2GetReal)
    SYM(fmi2DoStepTYPE, fmi2DoStep)
    SYM(fmi2GetFMUstateTYPE, fmi2GetFMUstate)
    SYM(fmi2SetFMUstateTYPE, fmi2SetFMUstate)
    SYM(fmi2FreeFMUstateTYPE, fmi2FreeFMUstate)
    SYM(fmi2SerializedFMUstateSizeTYPE, fmi2SerializedFMUstateSize)
    SYM(fmi2SerializeFMUstateTYPE, fmi2SerializeFMUstate)
    SYM(fmi2DeSerializeFMUstateTYPE, fmi2DeSerializeFMUstate)
    SYM(fmi2ResetTYPE, fmi2Reset)
    SYM(fmi2TerminateTYPE, fmi2Terminate)
    SYM(fmi2EnterContinuousTimeModeTYPE, fmi2EnterContinuousTimeMode)
    SYM(fmi2NewDiscreteStatesTYPE, fmi2NewDiscreteStates)
    SYM(fmi2GetContinuousStatesTYPE, fmi2GetContinuousStates)
    SYM(fmi2SetContinuousStatesTYPE, fmi2SetContinuousStates)
    SYM(fmi2GetDerivativesTYPE, fmi2GetDerivatives)
    SYM(fmi2SetTimeTYPE, fmi2SetTime)
    SYM(fmi2CompletedIntegratorStepTYPE, fmi2CompletedIntegratorStep)
    SYM(fmi2GetDirectionalDerivativeTYPE, fmi2GetDirectionalDerivative)
    for (i = 0; i < nu; i++) {
        u[i] = u_vr + (unsigned int)i;
        uv[i] = u0[i];
    }

    fmi2Component c = fmi2Instantiate("cs", fmi2CoSimulation, token, "file:///tmp", &cb, fmi2False, fmi2False);
    if (!c) return 1;
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1000.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    for (k = 0; k < 200; k++) {
        uv[0] = u0[0] * (k < 100 ? 1 : -1);
        CHECK(fmi2SetReal(c, u, nu, uv));
        CHECK(fmi2DoStep(c, 0.5 * k, 0.5, fmi2True));
        CHECK(fmi2GetReal(c, &y, 1, &yv));
        if (k == 50) CHECK(fmi2GetFMUstate(c, &state));
    }
    CHECK(fmi2SerializedFMUstateSize(c, state, &size));
    buffer = (fmi2Byte *)malloc(size);
    CHECK(fmi2SerializeFMUstate(c, state, buffer, size));
    CHECK(fmi2DeSerializeFMUstate(c, buffer, size, &copy));
    CHECK(fmi2SetFMUstate(c, copy));
    CHECK(fmi2DoStep(c, 25.5, 0.5, fmi2True));
    free(buffer);
    CHECK(fmi2FreeFMUstate(c, &state));
    CHECK(fmi2FreeFMUstate(c, &copy));
    if (fmi2GetReal(c, &bad, 1, &yv) != fmi2Error) return 1; /* logged, error state */
    CHECK(fmi2Reset(c));
    CHECK(fmi2Terminate(c) == fmi2Error ? fmi2OK : fmi2Error); /* not allowed right after reset */
    fmi2FreeInstance(c);

    c = fmi2Instantiate("me", fmi2ModelExchange, token, "file:///tmp", &cb, fmi2False, fmi2False);
    if (!c) return 1;
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    CHECK(fmi2NewDiscreteStates(c, &info));
    CHECK(fmi2EnterContinuousTimeMode(c));
    CHECK(fmi2SetReal(c, u, nu, uv));
    for (k = 0; k < 1000; k++) {
        fmi2Boolean enter, stop;
        CHECK(fmi2GetContinuousStates(c, x, nx));
        CHECK(fmi2GetDerivatives(c, dx, nx));
        for (i = 0; i < nx; i++) x[i] += 0.01 * dx[i];
        CHECK(fmi2SetTime(c, 0.01 * (k + 1)));
        CHECK(fmi2SetContinuousStates(c, x, nx));
        CHECK(fmi2CompletedIntegratorStep(c, fmi2True, &enter, &stop));
    }
    CHECK(fmi2GetDirectionalDerivative(c, &y, 1, u, 1, &seed, &sens));
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    return 0;
}

static int run3(void *lib, const char *token, unsigned int u_vr, unsigned int y_vr, size_t nx, size_t nu,
                const double *u0)
{
    fmi3ValueReference u[MAX_INPUTS], y = y_vr, bad = 99999;
    fmi3Float64 uv[MAX_INPUTS], yv = 0.0, x[64], dx[64], seed = 1.0, sens = 0.0, last = 0.0;
    fmi3FMUState state = NULL, copy = NULL;
    fmi3Byte *buffer;
    fmi3Boolean event, stop, early, need, nom, val, next;
    fmi3Float64 next_time;
    size_t size = 0, i;
    int k;
    SYM(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation)
    SYM(fmi3InstantiateModelExchangeTYPE, fmi3InstantiateModelExchange)
    SYM(fmi3FreeInstanceTYPE, fmi3FreeInstance)
    SYM(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    SYM(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode)
    SYM(fmi3SetFloat64TYPE, fmi3SetFloat64)
    SYM(fmi3GetFloat64TYPE, fmi3GetFloat64)
    SYM(fmi3DoStepTYPE, fmi3DoStep)
    SYM(fmi3GetFMUStateTYPE, fmi3GetFMUState)
    SYM(fmi3SetFMUStateTYPE, fmi3SetFMUState)
    SYM(fmi3FreeFMUStateTYPE, fmi3FreeFMUState)
    SYM(fmi3SerializedFMUStateSizeTYPE, fmi3SerializedFMUStateSize)
    SYM(fmi3SerializeFMUStateTYPE, fmi3SerializeFMUState)
    SYM(fmi3DeserializeFMUStateTYPE, fmi3DeserializeFMUState)
    SYM(fmi3ResetTYPE, fmi3Reset)
    SYM(fmi3TerminateTYPE, fmi3Terminate)
    SYM(fmi3EnterContinuousTimeModeTYPE, fmi3EnterContinuousTimeMode)
    SYM(fmi3UpdateDiscreteStatesTYPE, fmi3UpdateDiscreteStates)
    SYM(fmi3GetContinuousStatesTYPE, fmi3GetContinuousStates)
    SYM(fmi3SetContinuousStatesTYPE, fmi3SetContinuousStates)
    SYM(fmi3GetContinuousStateDerivativesTYPE, fmi3GetContinuousStateDerivatives)
    SYM(fmi3SetTimeTYPE, fmi3SetTime)
    SYM(fmi3CompletedIntegratorStepTYPE, fmi3CompletedIntegratorStep)
    SYM(fmi3GetDirectionalDerivativeTYPE, fmi3GetDirectionalDerivative)
    for (i = 0; i < nu; i++) {
        u[i] = u_vr + (unsigned int)i;
        uv[i] = u0[i];
    }

    fmi3Instance c = fmi3InstantiateCoSimulation("cs", token, "/tmp/", fmi3False, fmi3False, fmi3False, fmi3False,
                                                 NULL, 0, NULL, logger3, NULL);
    if (!c) return 1;
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, 1000.0));
    CHECK(fmi3ExitInitializationMode(c));
    for (k = 0; k < 200; k++) {
        uv[0] = u0[0] * (k < 100 ? 1 : -1);
        CHECK(fmi3SetFloat64(c, u, nu, uv, nu));
        CHECK(fmi3DoStep(c, 0.5 * k, 0.5, fmi3True, &event, &stop, &early, &last));
        CHECK(fmi3GetFloat64(c, &y, 1, &yv, 1));
        if (k == 50) CHECK(fmi3GetFMUState(c, &state));
    }
    CHECK(fmi3SerializedFMUStateSize(c, state, &size));
    buffer = (fmi3Byte *)malloc(size);
    CHECK(fmi3SerializeFMUState(c, state, buffer, size));
    CHECK(fmi3DeserializeFMUState(c, buffer, size, &copy));
    CHECK(fmi3SetFMUState(c, copy));
    CHECK(fmi3DoStep(c, 25.5, 0.5, fmi3True, &event, &stop, &early, &last));
    free(buffer);
    CHECK(fmi3FreeFMUState(c, &state));
    CHECK(fmi3FreeFMUState(c, &copy));
    if (fmi3GetFloat64(c, &bad, 1, &yv, 1) != fmi3Error) return 1;
    CHECK(fmi3Reset(c));
    fmi3FreeInstance(c);

    c = fmi3InstantiateModelExchange("me", token, "/tmp/", fmi3False, fmi3False, NULL, logger3);
    if (!c) return 1;
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    CHECK(fmi3ExitInitializationMode(c));
    CHECK(fmi3UpdateDiscreteStates(c, &need, &stop, &nom, &val, &next, &next_time));
    CHECK(fmi3EnterContinuousTimeMode(c));
    CHECK(fmi3SetFloat64(c, u, nu, uv, nu));
    for (k = 0; k < 1000; k++) {
        CHECK(fmi3GetContinuousStates(c, x, nx));
        CHECK(fmi3GetContinuousStateDerivatives(c, dx, nx));
        for (i = 0; i < nx; i++) x[i] += 0.01 * dx[i];
        CHECK(fmi3SetTime(c, 0.01 * (k + 1)));
        CHECK(fmi3SetContinuousStates(c, x, nx));
        CHECK(fmi3CompletedIntegratorStep(c, fmi3True, &event, &stop));
    }
    CHECK(fmi3GetDirectionalDerivative(c, &y, 1, u, 1, &seed, 1, &sens, 1));
    CHECK(fmi3Terminate(c));
    fmi3FreeInstance(c);
    return 0;
}

int main(int argc, char **argv)
{
    void *lib;
    int status, i;
    double u0[MAX_INPUTS];
    size_t nu = (size_t)(argc - 7);
    if (argc < 8 || nu > MAX_INPUTS) {
        fprintf(stderr, "usage: driver LIB VERSION TOKEN INPUT_VR OUTPUT_VR NX U0 [U1 ...] (at most %d inputs)\n",
                MAX_INPUTS);
        return 2;
    }
    for (i = 0; i < (int)nu; i++) u0[i] = atof(argv[7 + i]);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    if (argv[2][0] == '2')
        status = run2(lib, argv[3], (unsigned)atoi(argv[4]), (unsigned)atoi(argv[5]), (size_t)atoi(argv[6]), nu, u0);
    else
        status = run3(lib, argv[3], (unsigned)atoi(argv[4]), (unsigned)atoi(argv[5]), (size_t)atoi(argv[6]), nu, u0);
    dlclose(lib);
    printf("driver done: %d\n", status);
    return status;
}
"""


DRIVER_INPUTS = {"delta_cmd": 0.2, "piston_speed_cmd": 0.002, "thrust_cmd": 5.0}
"""Inputs the driver holds (rad, m/s, N; the elevator command changes sign half-way through the run)."""


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    assert shutil.which("valgrind"), "valgrind is needed (.ci/system_deps.sh installs it)"
    folder = tmp_path_factory.mktemp("driver")
    (folder / "driver.c").write_text(DRIVER)
    exe = folder / "driver"
    proc = subprocess.run(["cc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{fmi_header_dir()}",
                           "-o", str(exe), str(folder / "driver.c"), "-ldl"], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    return exe


@pytest.mark.parametrize("fmi_version,platform", ((2, "linux64"), (3, "x86_64-linux")))
def test_driver_runs_clean_under_valgrind(built_fmu, tmp_path, htauv_model, driver, fmi_version, platform):
    path = built_fmu(htauv_model, fmi_version, "both")
    with zipfile.ZipFile(path) as zf:
        zf.extractall(tmp_path)
    lib = tmp_path / "binaries" / platform / "htauv.so"
    md = read_model_description(path)
    vr = vrs(path)
    cmd = ["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=definite",
           "--error-exitcode=99", str(driver), str(lib), str(fmi_version), md.guid, str(vr["delta_cmd"]),
           str(vr["theta"]), str(htauv_model.nx), *(repr(DRIVER_INPUTS[n]) for n in htauv_model.input_names)]
    assert [vr[n] for n in htauv_model.input_names] == list(range(vr["delta_cmd"], vr["delta_cmd"] + htauv_model.nu))
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    report = proc.stderr
    assert proc.returncode == 0, report[-3000:]
    assert "driver done: 0" in proc.stdout
    assert re.search(r"ERROR SUMMARY: 0 errors from 0 contexts", report), report[-3000:]
    assert ("All heap blocks were freed" in report) or re.search(r"definitely lost: 0 bytes", report), report[-3000:]
    # the deliberate bad call was logged with its value reference
    assert "unknown value reference 99999" in report
