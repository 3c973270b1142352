"""Trim a steady 25 deg dive, then step the elevator and simulate 10 minutes.

    python examples/glide_simulation.py [OUT_DIR]
"""

import math
import sys
from pathlib import Path

import numpy as np

from plant import GliderModel, load_params
from plant.simulate import simulate
from plant.trim import steady_glide

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
out.mkdir(parents=True, exist_ok=True)

model = GliderModel(load_params("htauv"))
trim = steady_glide(model, glide_angle=math.radians(25), piston=0.05, depth=20.0)
print(f"trim: pitch {math.degrees(trim['theta']):.2f} deg, speed {trim['V']:.3f} m/s, "
      f"elevator {math.degrees(trim['delta']):.2f} deg")

t = np.arange(0.0, 600.0 + 0.5, 0.5)
u = np.tile(trim.u, (t.size, 1))
u[t >= 60.0, model.input_index("delta_cmd")] = math.radians(22.0)  # more elevator after one minute

result = simulate(model, trim.x, t, u)
result.to_csv(out / "glide_simulation.csv")
result.plot(out / "glide_simulation.png", label="elevator step at 60 s")
print(f"final depth {result['z'][-1]:.1f} m, pitch {math.degrees(result['theta'][-1]):.2f} deg")
