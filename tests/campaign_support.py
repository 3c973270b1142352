"""The campaign of the campaign tests: short missions, every kind of quantity, and runs that fail.

20 runs of a Latin hypercube x 2 controllers (MPC, no elevator) = 40 missions of one 2-6 m cycle:
model error on the moment and lift slopes, measurement-noise scale, sensor dropouts, a pitch-moment
burst, a stuck elevator late in the run, a slowed piston, and a piston stroke the controllers know
(``known_to_controller``): where it ends before the mission's piston set point (0.055 m) the
controllers cannot be built, and those runs are error rows.
"""

from __future__ import annotations

import math
from pathlib import Path

RUNS = 20
"""Runs (sampled cases) of the test campaign; each is flown by both controllers."""

CONTROLLERS = ("MPC", "no elevator")

CAMPAIGN = f"""
name = "test"
runs = {RUNS}
seed = 7
sampling = "lhs"

[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 6.0

[controllers.MPC]
kind = "mpc"
mpc = {{horizon = 15, blocks = 6, soft_stride = 3}}

[controllers."no elevator"]
kind = "no_elevator"

[uncertain.hydrodynamics]
KM = {{distribution = "uniform", relative = 0.2}}
KL = {{distribution = "normal", relative = 0.1, truncate = true}}

[uncertain.piston]
stroke_max = {{distribution = "uniform", low = 0.053, high = 0.075, known_to_controller = true}}

[faults]
noise_scale = {{distribution = "uniform", low = 0.5, high = 3.0}}
dropout = 0.02

[faults.pitch_burst]
start = {{distribution = "uniform", low = 5.0, high = 30.0}}
duration = 10.0
moment_coefficient = {{distribution = "normal", mean = 0.0, std = 2.0}}

[faults.stuck_elevator]
time = {{distribution = "uniform", low = 10.0, high = 60.0}}
angle = 0.05

[faults.slow_piston]
time = 0.0
fraction = {{distribution = "uniform", low = 0.5, high = 1.0}}

[report]
timeseries = [0]
"""


CAMPAIGN_SHORT = """runs = 4
[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 5.0
[controllers."no elevator"]
kind = "no_elevator"
[faults]
noise_scale = {distribution = "uniform", low = 0.5, high = 2.0}
"""
"""Four cheap runs of a 2-5 m cycle under the piston-only baseline: a campaign of a few seconds."""


def write_campaign(folder: Path, text: str = CAMPAIGN, name: str = "test.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def canonical(table) -> list[dict]:
    """The rows without the wall time, sorted by run and controller, NaN as None (comparable with ==)."""
    rows = table.drop_columns(["wall_time"]).to_pylist()
    for row in rows:
        for key, value in row.items():
            if isinstance(value, float) and math.isnan(value):
                row[key] = None
    return sorted(rows, key=lambda r: (r["run_id"], r["controller"]))
