"""Elevator effect at equal net buoyancy (the paper's figs 13-15).

Runs the HTAUV from a slow level glide with the piston at +-5 cm (dive/climb)
and the elevator at 0, 5, 10 and 15 deg (positive diving, negative surfacing),
prints the final values and saves the figure.

    python examples/elevator_effect.py [OUT_DIR]
"""

import sys
from pathlib import Path

from plant import GliderModel, load_params
from plant.elevator_study import format_table, plot_study, run_study

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
out.mkdir(parents=True, exist_ok=True)

model = GliderModel(load_params("htauv"))
runs = run_study(model, piston=0.05, deflections_deg=[0, 5, 10, 15], duration=300.0)

print(format_table(runs))
plot_study(runs, out / "elevator_effect.png")
print(f"figure: {out / 'elevator_effect.png'}")
