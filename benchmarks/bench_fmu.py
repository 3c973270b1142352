"""Wall time of 3600 s of Co-Simulation of the plant FMU at a 0.5 s communication step.

The FMU runs through FMPy's low-level API (FMU2Slave / FMU3Slave): once with the inputs held (doStep
only), once setting both inputs and reading all outputs every step as a master does. Beside it, the
CasADi simulation of the same run: the same fixed-step RK4 map called step by step from Python, the
same map unrolled in one call (``mapaccum``), and CVODES over the whole grid. Each time is the best of
``--repeat`` runs. Target: the FMU run under 50 ms.

    python benchmarks/bench_fmu.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from fmu.export import DEFAULT_STEP_SIZE, build_fmu, default_start
from plant import GliderModel, load_params
from plant.simulate import simulate, step_function

DURATION = 3600.0
STEP = 0.5
TARGET = 0.050


def best_of(repeat: int, run) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


def fmu_runner(path: Path, model: GliderModel, with_io: bool):
    md = read_model_description(path)
    cls = FMU2Slave if md.fmiVersion == "2.0" else FMU3Slave
    fmu = cls(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="bench")
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    u_vr = [vr[n] for n in model.input_names]
    y_vr = [vr[n] for n in model.output_names]
    set_real = fmu.setReal if md.fmiVersion == "2.0" else fmu.setFloat64
    get_real = fmu.getReal if md.fmiVersion == "2.0" else fmu.getFloat64
    n = int(round(DURATION / STEP))
    u = [0.1, 0.001]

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
                set_real(u_vr, u)
            fmu.doStep(t, STEP)
            if with_io:
                get_real(y_vr)
            t += STEP

    return fmu, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement (best is reported)")
    args = parser.parse_args()
    model = GliderModel(load_params("htauv"))
    x0, _ = default_start(model)
    n = int(round(DURATION / STEP))
    u = np.array([0.1, 0.001])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for version in (2, 3):
            path = build_fmu(model, Path(tmp) / f"htauv{version}.fmu", fmi_version=version, interface="cs")
            for with_io, label in ((False, "doStep only"), (True, "setReal + doStep + getReal")):
                fmu, run = fmu_runner(path, model, with_io)
                rows.append((f"FMU FMI {version}.0 CS, {label}", best_of(args.repeat, run)))
                fmu.terminate()
                fmu.freeInstance()
    F = step_function(model, STEP, method="rk4", substeps=int(round(STEP / DEFAULT_STEP_SIZE)))

    def casadi_loop() -> None:
        x = x0
        for _ in range(n):
            x = F(x, u, model.p0)

    unrolled = F.mapaccum(n)
    rows.append(("CasADi RK4 map, Python loop", best_of(args.repeat, casadi_loop)))
    rows.append(("CasADi RK4 map, mapaccum (one call)",
                 best_of(args.repeat, lambda: unrolled(x0, np.tile(u, (n, 1)).T, model.p0))))
    t_grid = np.arange(0.0, DURATION + STEP / 2, STEP)
    rows.append(("CasADi CVODES (plant.simulate)",
                 best_of(max(1, args.repeat // 2), lambda: simulate(model, x0, t_grid, u, stop_at_surface=False))))

    print(f"{DURATION:g} s at a {STEP:g} s communication step ({n} steps), fixed internal step "
          f"{DEFAULT_STEP_SIZE:g} s, best of {args.repeat}")
    width = max(len(r[0]) for r in rows)
    for label, seconds in rows:
        print(f"  {label:<{width}}  {seconds * 1e3:8.1f} ms")
    fmu_time = min(s for label, s in rows if label.endswith("doStep only"))
    verdict = "met" if fmu_time < TARGET else "NOT met"
    print(f"target: FMU run under {TARGET * 1e3:g} ms -- {verdict} ({fmu_time * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
