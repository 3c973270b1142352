"""Export the HTAUV plant as an FMU and run it with FMPy.

Builds an FMI 2.0 FMU with both Co-Simulation and Model Exchange, checks it with FMPy's validator,
simulates five minutes of an elevator step with each interface and prints where the vehicle ends up.

    python examples/build_fmu.py [OUT_DIR]
"""

import math
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from fmu.export import build_fmu
from plant import GliderModel, load_params

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
model = GliderModel(load_params("htauv"))
fmu = build_fmu(model, out / "htauv.fmu", fmi_version=2, interface="both")

problems = validate_fmu(str(fmu))
print(f"built {fmu}: {len(problems)} validation problems")

# Elevator 5 degrees trailing edge down from t = 60 s, piston held (SI units: rad, m/s).
commands = np.array([(0.0, 0.0, 0.0), (60.0, 0.0, 0.0), (60.0, math.radians(5.0), 0.0),
                     (300.0, math.radians(5.0), 0.0)],
                    dtype=[("time", float), ("delta_cmd", float), ("piston_speed_cmd", float)])
for interface in ("CoSimulation", "ModelExchange"):
    result = simulate_fmu(str(fmu), fmi_type=interface, stop_time=300.0, output_interval=0.5, input=commands,
                          output=["z", "theta", "V"])
    print(f"{interface:>14}: depth {result['z'][-1]:7.2f} m, pitch {math.degrees(result['theta'][-1]):6.2f} deg, "
          f"speed {result['V'][-1]:.3f} m/s after {result['time'][-1]:g} s")
