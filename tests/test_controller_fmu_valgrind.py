"""Memory check of the controller FMU (check 3): a small C driver runs two instances of it in one process
under valgrind memcheck.

The driver (FMI 2.0 and 3.0, compiled here with warnings as errors against the FMI headers FMPy ships)
loads the FMU's shared library with dlopen, instantiates two controllers and steps them alternately through a dive of
measured states (one of them with a dropout: a NaN), sets a baked setting (refused, the instance goes on),
an unknown mode (refused, then reset and stepped again), and frees everything. Valgrind must report zero
errors and no leak; and the heap allocations of a run of 20 steps and of one of 200 must be as many: none
after instantiation.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmu_support import core_fmu_settings

from fmu.export import fmi_header_dir

DRIVER = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
#include "vrs.h"

#define CHECK(call) do { int s_ = (int)(call); \
    if (s_ > 1) { fprintf(stderr, "%s failed: %d\n", #call, s_); return 1; } } while (0)
#define SYM(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)category;
    if (status > fmi2Warning) fprintf(stderr, "[%s] %s\n", name, message);
}

int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference y[NY] = Y_VRS, u[NU] = U_VRS, mode = MODE_VR, baked = BAKED_VR;
    fmi2Real yv[NY], uv[NU], bad = 1.0;
    fmi2Integer glide = GLIDE, unknown = 99;
    fmi2Component c[2];
    int k, i, n;
    void *lib;
    if (argc != 4) { fprintf(stderr, "usage: driver LIB GUID STEPS\n"); return 2; }
    n = atoi(argv[3]);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    {
        SYM(fmi2Instantiate) SYM(fmi2FreeInstance) SYM(fmi2SetupExperiment) SYM(fmi2EnterInitializationMode)
        SYM(fmi2ExitInitializationMode) SYM(fmi2SetReal) SYM(fmi2GetReal) SYM(fmi2SetInteger) SYM(fmi2DoStep)
        SYM(fmi2Reset) SYM(fmi2Terminate)
        for (i = 0; i < 2; i++) {
            c[i] = fmi2Instantiate(i ? "b" : "a", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
            if (!c[i]) return 1;
            CHECK(fmi2SetupExperiment(c[i], fmi2False, 0.0, 0.0, fmi2False, 0.0));
            CHECK(fmi2EnterInitializationMode(c[i]));
            CHECK(fmi2ExitInitializationMode(c[i]));
            CHECK(fmi2SetInteger(c[i], &mode, 1, &glide));
        }
        for (k = 0; k < n; k++) {
            for (i = 0; i < 2; i++) {
                START_MEASUREMENT(yv, k, i);
                if (i == 1 && k == n / 2) yv[1] = NAN;
                CHECK(fmi2SetReal(c[i], y, NY, yv));
                CHECK(fmi2DoStep(c[i], SAMPLE_TIME * k, SAMPLE_TIME, fmi2True));
                CHECK(fmi2GetReal(c[i], u, NU, uv));
            }
        }
        if (fmi2SetReal(c[0], &baked, 1, &bad) != fmi2Error) return 1;
        CHECK(fmi2DoStep(c[0], SAMPLE_TIME * n, SAMPLE_TIME, fmi2True));
        CHECK(fmi2SetInteger(c[1], &mode, 1, &unknown));
        if (fmi2DoStep(c[1], SAMPLE_TIME * n, SAMPLE_TIME, fmi2True) != fmi2Error) return 1;
        CHECK(fmi2Reset(c[1]));
        CHECK(fmi2SetupExperiment(c[1], fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(c[1]));
        CHECK(fmi2ExitInitializationMode(c[1]));
        START_MEASUREMENT(yv, 0, 1);
        CHECK(fmi2SetReal(c[1], y, NY, yv));
        CHECK(fmi2DoStep(c[1], 0.0, SAMPLE_TIME, fmi2True));
        CHECK(fmi2Terminate(c[0]));
        fmi2FreeInstance(c[0]);
        fmi2FreeInstance(c[1]);
    }
    dlclose(lib);
    printf("driver done\n");
    return 0;
}
"""

DRIVER3 = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi3Functions.h"
#include "vrs.h"

#define CHECK(call) do { int s_ = (int)(call); \
    if (s_ > 1) { fprintf(stderr, "%s failed: %d\n", #call, s_); return 1; } } while (0)
#define SYM(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)category;
    if (status > fmi3Warning) fprintf(stderr, "%s\n", message);
}

int main(int argc, char **argv)
{
    fmi3ValueReference y[NY] = Y_VRS, u[NU] = U_VRS, mode = MODE_VR, baked = BAKED_VR;
    fmi3Float64 yv[NY], uv[NU], bad = 1.0, last = 0.0;
    fmi3Int32 glide = GLIDE, unknown = 99;
    fmi3Boolean event, stop, early;
    fmi3Instance c[2];
    int k, i, n;
    void *lib;
    if (argc != 4) { fprintf(stderr, "usage: driver LIB TOKEN STEPS\n"); return 2; }
    n = atoi(argv[3]);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    {
        SYM(fmi3InstantiateCoSimulation) SYM(fmi3FreeInstance) SYM(fmi3EnterInitializationMode)
        SYM(fmi3ExitInitializationMode) SYM(fmi3SetFloat64) SYM(fmi3GetFloat64) SYM(fmi3SetInt32) SYM(fmi3DoStep)
        SYM(fmi3Reset) SYM(fmi3Terminate)
        for (i = 0; i < 2; i++) {
            c[i] = fmi3InstantiateCoSimulation(i ? "b" : "a", argv[2], "", fmi3False, fmi3False, fmi3False,
                                               fmi3False, NULL, 0, NULL, logger, NULL);
            if (!c[i]) return 1;
            CHECK(fmi3EnterInitializationMode(c[i], fmi3False, 0.0, 0.0, fmi3False, 0.0));
            CHECK(fmi3ExitInitializationMode(c[i]));
            CHECK(fmi3SetInt32(c[i], &mode, 1, &glide, 1));
        }
        for (k = 0; k < n; k++) {
            for (i = 0; i < 2; i++) {
                START_MEASUREMENT(yv, k, i);
                if (i == 1 && k == n / 2) yv[1] = NAN;
                CHECK(fmi3SetFloat64(c[i], y, NY, yv, NY));
                CHECK(fmi3DoStep(c[i], SAMPLE_TIME * k, SAMPLE_TIME, fmi3True, &event, &stop, &early, &last));
                CHECK(fmi3GetFloat64(c[i], u, NU, uv, NU));
            }
        }
        if (fmi3SetFloat64(c[0], &baked, 1, &bad, 1) != fmi3Error) return 1;
        CHECK(fmi3DoStep(c[0], SAMPLE_TIME * n, SAMPLE_TIME, fmi3True, &event, &stop, &early, &last));
        CHECK(fmi3SetInt32(c[1], &mode, 1, &unknown, 1));
        if (fmi3DoStep(c[1], SAMPLE_TIME * n, SAMPLE_TIME, fmi3True, &event, &stop, &early, &last) != fmi3Error)
            return 1;
        CHECK(fmi3Reset(c[1]));
        CHECK(fmi3EnterInitializationMode(c[1], fmi3False, 0.0, 0.0, fmi3False, 0.0));
        CHECK(fmi3ExitInitializationMode(c[1]));
        START_MEASUREMENT(yv, 0, 1);
        CHECK(fmi3SetFloat64(c[1], y, NY, yv, NY));
        CHECK(fmi3DoStep(c[1], 0.0, SAMPLE_TIME, fmi3True, &event, &stop, &early, &last));
        CHECK(fmi3Terminate(c[0]));
        fmi3FreeInstance(c[0]);
        fmi3FreeInstance(c[1]);
    }
    dlclose(lib);
    printf("driver done\n");
    return 0;
}
"""

DIVE = {"z": (5.0, 0.05), "theta": (-0.35, 0.0), "q": (0.0, 0.0), "d_p": (0.05, 0.0), "delta": (0.1, 0.0)}
"""Measured signals of the driver's dive: ``value = start + rate * step`` (m, rad, rad/s, m, rad)."""


def vrs_header(md, measured: list[str], inputs: list[str]) -> str:
    vr = {v.name: v.valueReference for v in md.modelVariables}
    start = " ".join(f"(y)[{i}] = {DIVE[n][0]!r} + {DIVE[n][1]!r} * (k) + 0.001 * (i);" for i, n in enumerate(measured))
    return (f"#define NY {len(measured)}\n#define NU {len(inputs)}\n"
            f"#define Y_VRS {{{', '.join(str(vr[n]) for n in measured)}}}\n"
            f"#define U_VRS {{{', '.join(str(vr[n]) for n in inputs)}}}\n"
            f"#define MODE_VR {vr['mode']}\n#define BAKED_VR {vr['baked.mpc.horizon']}\n"
            f"#define GLIDE {int(md.modelVariables[vr['mode']].start)}\n"
            f"#define SAMPLE_TIME {float(md.defaultExperiment.stepSize)!r}\n"
            f"#define START_MEASUREMENT(y, k, i) do {{ {start} }} while (0)\n")


@pytest.fixture(scope="module", params=(2, 3), ids=("fmi2", "fmi3"))
def controller(request, tmp_path_factory, built_controller_fmu, htauv_model):
    assert shutil.which("valgrind"), "valgrind is needed (.ci/system_deps.sh installs it)"
    version = request.param
    folder = tmp_path_factory.mktemp(f"valgrind{version}")
    settings = core_fmu_settings()
    path = built_controller_fmu(htauv_model, version, settings)
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder / "unzipped")
    md = read_model_description(path)
    (folder / "vrs.h").write_text(vrs_header(md, list(settings.estimator.measurements), list(htauv_model.input_names)))
    (folder / "driver.c").write_text(DRIVER if version == 2 else DRIVER3)
    exe = folder / "driver"
    proc = subprocess.run(["cc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{fmi_header_dir()}",
                           f"-I{folder}", "-o", str(exe), str(folder / "driver.c"), "-ldl", "-lm"],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    platform = "linux64" if version == 2 else "x86_64-linux"
    return exe, folder / "unzipped" / "binaries" / platform / "htauv_mpc.so", md.guid


def memcheck(controller, steps: int) -> str:
    exe, lib, guid = controller
    cmd = ["valgrind", "--tool=memcheck", "--leak-check=full", "--error-exitcode=99", str(exe), str(lib), guid,
           str(steps)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0 and "driver done" in proc.stdout, proc.stderr[-3000:]
    return proc.stderr


def test_two_controllers_run_clean_under_valgrind_and_allocate_nothing_per_step(controller):
    reports = {steps: memcheck(controller, steps) for steps in (20, 200)}
    allocs = {}
    for steps, report in reports.items():
        assert re.search(r"ERROR SUMMARY: 0 errors from 0 contexts", report), report[-3000:]
        assert "All heap blocks were freed" in report, report[-3000:]
        found = re.search(r"total heap usage: ([\d,]+) allocs", report)
        assert found, report[-2000:]
        allocs[steps] = int(found.group(1).replace(",", ""))
    assert allocs[20] == allocs[200], allocs  # 400 more doStep calls, no more allocations
    # the deliberate refusals were logged
    assert "'baked.mpc.horizon' is baked into this FMU at export" in reports[20]
    assert "unknown mode" in reports[20]
