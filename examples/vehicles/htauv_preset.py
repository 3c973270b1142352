"""Write the htauv preset (plant/presets/htauv.toml) from the twin-hull vehicle's geometry file.

Every value the geometry gives comes from ``htauv params from-geometry`` (the method is written above
it); the values it cannot give (limits, time constants, thrust, energy, the stall model) are the
preset's own, each with the reason written above it here.

Usage: python examples/vehicles/htauv_preset.py [OUT_FILE]   (default: the preset itself)
"""

from __future__ import annotations

import sys
from pathlib import Path

from plant.geometry import from_geometry
from plant.params import params_from_dict, params_to_dict, save_params
from plant.params.sections import Params

HERE = Path(__file__).resolve().parent
GEOMETRY = HERE / "htauv_geometry.toml"
PRESET = HERE.parents[1] / "plant" / "presets" / "htauv.toml"

INTRO = """\
Hybrid twin AUV (HTAUV): two Myring torpedo hulls joined by an aluminium wing plate, a piston
buoyancy engine in each hull (synchronised, modelled as one piston), a pair of tail elevators and a
thruster at the tail of each hull (seed, section 2). SI units throughout; angles in rad.

The source paper gives only the piston radius (0.05 m), the coupling of piston displacement d_p to
net buoyancy m_0 = 2*rho*pi*r^2*d_p (eqs 3-4) and to the piston position (eq 37), the CFD ranges
(0.25-1.5 m/s, -12..+12 deg) and the form of the hydrodynamic model (eqs 56-58). This file is
written by examples/vehicles/htauv_preset.py from examples/vehicles/htauv_geometry.toml (a 1.6 m,
75 kg twin-hull vehicle) through htauv params from-geometry: above each value, the method that gave
it, or for a value the geometry cannot give, why it was chosen. Do not edit the values here: change
the geometry file or the reasons in the script and run it again.
"""

REASONS = {
    "environment.g": "standard gravity",
    "environment.density_gradient": "A uniform, still water column (the paper's). A stratified column, a hull that "
                                    "compresses and currents are optional: density_gradient or density_table, "
                                    "temperature_gradient, current_x, current_x_gradient, current_z here, "
                                    "compressibility and thermal_expansion in [body].",
    "body.compressibility": "a rigid hull (the paper's)",
    "hydrodynamics.form": "the coefficients in kg/m and kg, as the geometry and the seed's fits give them",
    "hydrodynamics.stall_angle": "Eqs 56-58 hold over the CFD range and, as the linear lift of a low-aspect-ratio "
                                 "plate does, up to 20 deg; past it the forces blend over 10 deg into the "
                                 "cross-flow drag (KD90, KM90).",
    "hydrodynamics.fit_alpha_max": "The range the estimates are meant for: attached flow at small angles, the "
                                   "seed's CFD grid (|alpha| <= 12 deg, 0.25-1.5 m/s), where fit-hydro would "
                                   "replace them by fitted ones.",
    "hydrodynamics.reference_area": "unused with form 'dimensional'",
    "piston.max_speed": "a lead-screw piston drive: 2 mm/s, 60 s from end to end",
    "elevator.max_angle": "25 deg: the elevators' travel",
    "elevator.max_rate": "10 deg/s, a small waterproof servo",
    "elevator.time_constant": "the servo's lag",
    "thruster.max_thrust": "The seed gives no thruster data. A comparable single-hull hybrid glider reaches about "
                           "1.2 m/s on its thruster; with KD0 = 6.06 kg/m, 10 N gives about 1.2 m/s in level flight.",
    "thruster.max_rate": "a small brushless drive: 0.5 s from zero to full thrust",
    "thruster.time_constant": "the drive and propeller's spin-up",
    "thruster.efficiency": "What momentum theory leaves out: the model's power is the ideal power of the two disks "
                           "(T (|v1|/2 + sqrt(v1^2/4 + T/(2 rho A))): ideal efficiency 0.86 at 1 m/s, counted "
                           "there once), divided by this: motor and drive (0.7) times the blades' profile and "
                           "swirl losses (0.81: an open-water propeller efficiency of 0.7 over the ideal 0.86).",
    "thruster.min_thrust": "forward only (fixed-pitch propellers)",
    "energy.hotel_load": "sensors, computer, navigation and communications of a small inspection vehicle at its "
                         "quietest",
    "energy.pump_efficiency": "a lead-screw piston drive with its motor: half the electric power becomes pressure "
                              "work",
}
"""Why each value the geometry cannot give is what it is (keys absent here keep their field's description)."""


SIGNIFICANT_DIGITS = 4
"""The estimates are written to 4 significant digits: the methods are good to a few per cent at best, and
the file stays readable (75.08 kg displaced against 72.08 + 3 kg: neutral at mid-stroke exactly)."""


def rounded(params: Params, keys: list[str]) -> Params:
    """``params`` with the numbers named in ``keys`` (``section.key``) rounded to :data:`SIGNIFICANT_DIGITS`."""
    data = params_to_dict(params)
    for name in keys:
        sec, key = name.split(".")
        if isinstance(data[sec][key], float):
            data[sec][key] = float(f"{data[sec][key]:.{SIGNIFICANT_DIGITS}g}")
    return params_from_dict(data, "the htauv geometry's estimates")


def main(out: Path) -> None:
    result = from_geometry(GEOMETRY, base="htauv")
    unknown = sorted(set(REASONS) - set(result.kept))
    if unknown:
        raise SystemExit(f"REASONS names keys the geometry gives or the set lacks: {', '.join(unknown)}")
    header = INTRO + (f"\n{len(result.estimated)} values from the geometry (to {SIGNIFICANT_DIGITS} significant "
                      f"digits), {len(result.kept)} the geometry cannot give (kept from the previous preset).")
    path = save_params(rounded(result.params, result.estimated), out, header=header,
                       comments=result.comments | REASONS)
    print(f"wrote {path} ({len(result.estimated)} values from the geometry, {len(result.kept)} kept)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else PRESET)
