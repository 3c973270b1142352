"""A hybrid mission: glide, descend, inspect on the thrusters, hover, surface; MPC and PID side by side,
and the energy trade-off of gliding against propelled flight.

Run: ``python examples/hybrid_mission.py [OUT_DIR]`` (default ``out/example_hybrid``). The same mission
as ``htauv mission examples/missions/survey.toml --out OUT_DIR``; the README's figure is this script's
``mission.png``.
"""

import sys
from pathlib import Path

from controller.kinds import plan_controllers
from controller.missions.plan import load_plan
from controller.missions.plan_flight import fly_plan
from controller.reports.legs import leg_table, write_plan_outputs
from controller.reports.tradeoff import glide_level_tradeoff
from controller.settings import load_settings
from plant import GliderModel, load_params

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/example_hybrid")
out.mkdir(parents=True, exist_ok=True)

model = GliderModel(load_params("htauv"))
settings = load_settings()  # controller/presets/mpc.toml, with its [mpc.level] and [mpc.hover] tables
plan = load_plan(Path(__file__).resolve().parent / "missions" / "survey.toml")

results = fly_plan(plan_controllers(model, plan, settings), seed=0)
for r in results:
    print(f"{r.name}: {r.status}")
rows = write_plan_outputs(results, plan, out, "HTAUV survey: glide, descend, inspect, hover, surface")
print(leg_table(rows))

# When does gliding pay? Energy per km against the hotel load, from a sawtooth and a level trim.
tradeoff = glide_level_tradeoff(model, settings, speed=1.0, depth=30.0)
print(tradeoff.describe())
hotel = model.params.energy.hotel_load
glide, level = tradeoff.per_km_Wh(hotel)
print(f"at this vehicle's hotel load of {hotel:g} W: gliding {glide:.2f} Wh/km, propelled {level:.2f} Wh/km")
print(f"figure: {out / 'mission.png'}")
