"""Estimate the twin-hull vehicle's coefficients from its geometry file, save the parameter set and fly
a 25 deg dive with it.

Usage: python examples/from_geometry.py [OUT_DIR]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from plant import GliderModel
from plant.geometry import from_geometry
from plant.params import load_params, save_params
from plant.trim import steady_glide

GEOMETRY = Path(__file__).resolve().parent / "vehicles" / "htauv_geometry.toml"


def main(out: Path) -> None:
    result = from_geometry(GEOMETRY)
    for d in result.estimate.derivatives.values():
        print(f"{d.name:<10} {d.value:10.4g} {d.unit:<12} {d.method}")
    path = save_params(result.params, out / "htauv_from_geometry.toml", header=result.header, comments=result.comments)
    params = load_params(str(path))
    trim = steady_glide(GliderModel(params), glide_angle=math.radians(25.0), piston=0.048)
    print(f"elevator lever arm {result.checks['elevator_lever']:.3f} m, "
          f"cross-flow centre {result.checks['cross_flow_centre']:.3f} m, "
          f"pitch damping at rest {result.checks['hover_pitch_damping']:.1f} N m s^2")
    print(f"25 deg dive at d_p = 0.048 m: V = {trim['V']:.3f} m/s, pitch {math.degrees(trim['theta']):.2f} deg, "
          f"elevator {math.degrees(trim['delta']):.2f} deg")
    print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "results"))
