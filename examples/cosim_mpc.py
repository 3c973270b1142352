"""The MPC against the plant FMU, co-simulated with FMPy, compared with the CasADi closed loop.

Builds an FMI 2.0 Co-Simulation FMU of the HTAUV, flies one short sawtooth cycle with the MPC
against it and against the CasADi plant on the FMU's own RK4 step -- the same closed-loop master
over two plants -- and prints how far apart the two runs are.

    python examples/cosim_mpc.py [OUT_DIR]
"""

import math
import sys
from pathlib import Path

import numpy as np

from controller.closed_loop import compare, run_mission
from controller.mpc import MpcController
from controller.settings import load_settings
from fmu.cosim import FmuPlant
from fmu.export import build_fmu
from plant import GliderModel, load_params

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/example_cosim")
model = GliderModel(load_params("htauv"))
fmu = build_fmu(model, out / "htauv_cs.fmu", fmi_version=2, interface="cs")

settings = load_settings(mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 20.0,
                                  "glide_angle": math.radians(25.0)})
with FmuPlant(fmu) as plant:
    step = plant.fixed_step_size  # the FMU's internal RK4 step (s)
    against_fmu = run_mission(MpcController(model, settings), plant=plant, noise=False)
against_casadi = run_mission(MpcController(model, settings), noise=False, rk4_step=step)

against_fmu.to_csv(out / "cosim_fmu.csv")
difference = compare(against_fmu, against_casadi, ["delta_cmd", "piston_speed_cmd", "z", "theta"])
print(f"{against_fmu.t[-1]:g} s against {fmu.name} in {against_fmu.wall_time:.2f} s of wall time")
for name in ("delta_cmd", "piston_speed_cmd", "z", "theta"):
    print(f"  largest |FMU - CasADi| of {name:<17} {difference[name]:.3e} "
          f"({difference[name + '_rel']:.1e} of its range)")
print(f"final pitch {np.degrees(against_fmu['theta'][-1]):.2f} deg, depth {against_fmu['z'][-1]:.2f} m")
