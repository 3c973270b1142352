"""A sawtooth mission under the MPC, with a PID baseline, against the nonlinear HTAUV plant.

Run: ``python examples/mpc_mission.py [OUT_DIR]`` (default ``out/example_mpc``).
"""

import math
import sys

from controller.baselines import PidController
from controller.closed_loop import run_mission
from controller.mpc import MpcController
from controller.reports.mission import summary_table, write_mission_outputs
from controller.settings import load_settings
from plant import GliderModel, load_params

out = sys.argv[1] if len(sys.argv) > 1 else "out/example_mpc"

model = GliderModel(load_params("htauv"))
# The shipped defaults (controller/presets/mpc.toml), with a short mission: one cycle
# between 3 and 20 m at a 25 deg glide angle.
settings = load_settings(mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 20.0,
                                  "glide_angle": math.radians(25.0)})

mpc = MpcController(model, settings)
pid = PidController(model, settings)
results = [run_mission(mpc), run_mission(pid)]

print(summary_table(results))
paths = write_mission_outputs(results, out, "HTAUV, one 3-20 m cycle at 25 deg")
print(f"figure: {paths['figure']}")
