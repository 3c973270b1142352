"""Linear analysis of a steady 25 deg dive: modes, margins of two state feedbacks, report files.

    python examples/analyze_glide.py [OUT_DIR]

Trims the HTAUV with the piston at 0.8 of its stroke, linearises it, prints the
mode table and the margins of the loop broken at the elevator for the default
LQR and for a second LQR that uses the elevator harder, and writes the
Markdown/JSON report with its figures to OUT_DIR (default ``out/analyze_glide``).
"""

import math
import sys
from pathlib import Path

import numpy as np

from controller.analysis import analyze_glide, design_lqr, stability_map, zero_deflection_glides
from controller.analysis.report import margins_table, mode_table, write_report
from plant import GliderModel, load_params
from plant.linearize import linearize_trim
from plant.trim import steady_glide

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/analyze_glide")

model = GliderModel(load_params("htauv"))
trim = steady_glide(model, glide_angle=math.radians(25), piston=0.048)
print(f"dive at {math.degrees(trim['zeta']):.1f} deg, {trim['V']:.3f} m/s, "
      f"elevator {math.degrees(trim['delta']):.1f} deg")

# A second gain to compare with the default LQR: a tenth of the elevator weight in R (a tighter pitch loop).
lin = linearize_trim(model, trim)
default = design_lqr(lin)
tight = design_lqr(lin, R=np.diag(default.R) * [0.1, 1.0])

analysis = analyze_glide(model, trim, gains={"lqr, elevator R / 10": (tight.K, tight.states, tight.inputs)})
print(mode_table(analysis))
print()
print(margins_table(analysis))

# A small stability map (5 glide angles x 6 speeds, dive only) and the zero-elevator glides.
angles = np.radians(np.linspace(15, 45, 5))
speeds = np.linspace(0.4, 1.0, 6)
maps = [stability_map(model, angles, speeds)]
families = [zero_deflection_glides(model, n=8)]

paths = write_report(analysis, out, maps=maps, families=families)
print()
print("wrote " + ", ".join(str(p) for p in paths.values()))
