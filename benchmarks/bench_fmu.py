"""Wall time of 3600 s of Co-Simulation of the plant FMU at a 0.5 s communication step.

The FMU runs through FMPy's low-level API (FMU2Slave / FMU3Slave): once with the inputs held (doStep
only), once setting every input and reading all outputs every step as a master does. Beside it, the
CasADi simulation of the same run: the same fixed-step RK4 map called step by step from Python, the
same map unrolled in one call (``mapaccum``), and CVODES over the whole grid. Each time is the median of
``--repeat`` runs, all measured side by side in one run; ratios are to the FMI 2.0 doStep-only run.
The loops call FMPy's ctypes bindings of the FMI functions (``fmi2DoStep``, ``fmi2SetReal``,
``fmi2GetReal`` and their FMI 3.0 counterparts) with ctypes arrays allocated once, as a master with a
fixed variable set would; FMPy's convenience wrappers (``doStep``, ``setReal``, ``getReal``) build
those arguments on every call, which costs about as much as the step itself. Target: the FMU run under 50 ms.

    python benchmarks/bench_fmu.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from fmu.export import DEFAULT_STEP_SIZE, build_fmu, steady_dive_start
from plant import GliderModel, load_params
from plant.simulate import simulate, step_function

DURATION = 3600.0
STEP = 0.5
TARGET = 0.050
HELD_INPUTS = {"delta_cmd": 0.1, "piston_speed_cmd": 0.001, "thrust_cmd": 0.0}
"""The inputs held over the run (rad, m/s, N), by name."""


def held_inputs(model: GliderModel) -> list[float]:
    """:data:`HELD_INPUTS` over the model's inputs, in their order."""
    return [HELD_INPUTS[n] for n in model.input_names]


def median_of(repeat: int, run) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def fmu_runner(path: Path, model: GliderModel, with_io: bool):
    md = read_model_description(path)
    cls = FMU2Slave if md.fmiVersion == "2.0" else FMU3Slave
    fmu = cls(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="bench")
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    u_vr = [vr[n] for n in model.input_names]
    y_vr = [vr[n] for n in model.output_names]
    n = round(DURATION / STEP)
    u_refs = (ctypes.c_uint32 * len(u_vr))(*u_vr)
    y_refs = (ctypes.c_uint32 * len(y_vr))(*y_vr)
    u_vals = (ctypes.c_double * len(u_vr))(*held_inputs(model))
    y_vals = (ctypes.c_double * len(y_vr))()
    if md.fmiVersion == "2.0":
        def do_step(t: float) -> None:
            fmu.fmi2DoStep(fmu.component, t, STEP, 1)

        def set_inputs() -> None:
            fmu.fmi2SetReal(fmu.component, u_refs, len(u_vr), u_vals)

        def get_outputs() -> None:
            fmu.fmi2GetReal(fmu.component, y_refs, len(y_vr), y_vals)
    else:
        flags = [ctypes.c_bool() for _ in range(3)]
        last_time = ctypes.c_double()
        refs = [ctypes.byref(f) for f in flags] + [ctypes.byref(last_time)]

        def do_step(t: float) -> None:
            fmu.fmi3DoStep(fmu.component, t, STEP, True, *refs)

        def set_inputs() -> None:
            fmu.fmi3SetFloat64(fmu.component, u_refs, len(u_vr), u_vals, len(u_vr))

        def get_outputs() -> None:
            fmu.fmi3GetFloat64(fmu.component, y_refs, len(y_vr), y_vals, len(y_vr))

    def run() -> None:
        fmu.reset()
        if md.fmiVersion == "2.0":
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        t = 0.0
        for _ in range(n):
            if with_io:
                set_inputs()
            do_step(t)
            if with_io:
                get_outputs()
            t += STEP

    return fmu, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement (the median is reported)")
    args = parser.parse_args()
    model = GliderModel(load_params("htauv"))
    x0, _ = steady_dive_start(model)
    n = round(DURATION / STEP)
    u = np.array(held_inputs(model))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for version in (2, 3):
            path = build_fmu(model, Path(tmp) / f"htauv{version}.fmu", fmi_version=version, interface="cs")
            for with_io, label in ((False, "doStep only"), (True, "set inputs + doStep + get outputs")):
                fmu, run = fmu_runner(path, model, with_io)
                rows.append((f"FMU FMI {version}.0 CS, {label}", median_of(args.repeat, run)))
                fmu.terminate()
                fmu.freeInstance()
    F = step_function(model, STEP, method="rk4", substeps=round(STEP / DEFAULT_STEP_SIZE))

    def casadi_loop() -> None:
        x = x0
        for _ in range(n):
            x = F(x, u, model.p0)

    unrolled = F.mapaccum(n)
    rows.append(("CasADi RK4 map, Python loop", median_of(args.repeat, casadi_loop)))
    rows.append(("CasADi RK4 map, mapaccum (one call)",
                 median_of(args.repeat, lambda: unrolled(x0, np.tile(u, (n, 1)).T, model.p0))))
    t_grid = np.arange(0.0, DURATION + STEP / 2, STEP)
    rows.append(("CasADi CVODES (plant.simulate)",
                 median_of(max(1, args.repeat // 2), lambda: simulate(model, x0, t_grid, u, stop_at_surface=False))))

    print(f"{DURATION:g} s at a {STEP:g} s communication step ({n} steps), fixed internal step "
          f"{DEFAULT_STEP_SIZE:g} s, median of {args.repeat}")
    width = max(len(r[0]) for r in rows)
    ref = rows[0][1]
    print(f"  {'run':<{width}}  {'median':>8}     {'ratio':>6}")
    for label, seconds in rows:
        print(f"  {label:<{width}}  {seconds * 1e3:8.1f} ms  {seconds / ref:6.2f}")
    for label, seconds in rows[:4]:
        verdict = "met" if seconds < TARGET else "NOT met"
        print(f"target: under {TARGET * 1e3:g} ms -- {verdict} for {label} ({seconds * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
