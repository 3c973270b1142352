"""Plans, physics and limits refused before the first step, for ``tests/test_bad_input.py``: envelopes above
the surface, starts outside the envelope, plans too long to build or to fly, water columns that are not
physical at the depths a trim or a mission reaches, parameter values legal one by one but absurd
together (the message names the parameter), a failed simulation's library chatter held to one line,
and the MPC horizon's and the mission's step limits. ``PLAN_FILES`` are written into ``{files}``.
"""

from __future__ import annotations

from bad_input_campaign_cases import toml_text
from bad_input_files import CAMPAIGN, SURVEY_PLAN_PATH, _param

__all__ = ["PLAN_CASES", "PLAN_FILES"]

PLAN_CASES: list[tuple[list[str], str]] = []
PLAN_FILES: dict[str, str | bytes] = {}
OUT = ["--out", "{out}"]


def case(argv: list[str], expected: str) -> None:
    PLAN_CASES.append((argv, expected))


def _survey(old: str, new: str) -> str:
    return _param(old, new, SURVEY_PLAN_PATH.read_text("utf-8"))


def _hovers(count: int, duration: float, timeout: float | None = None) -> str:
    leg = {"kind": "hover", "depth": 10.0, "duration": duration, **({"timeout": timeout} if timeout else {})}
    body = toml_text({"name": "hovers", "start": {"depth": 10.0}})
    return body + "".join("[[legs]]\n" + toml_text(leg) for _ in range(count))


PLAN_FILES.update({
    "pl_top_above.toml": _survey("top = 0.0", "top = -10.0"),
    "pl_start_outside.toml": _survey("depth = 0.0       # m", "depth = 70.0"),
    "pl_start_above_top.toml": _survey("top = 0.0", "top = 2.0"),
    "pl_5000_legs.toml": _hovers(5000, 100.0),
    "pl_hover_timeout.toml": _hovers(1, 100.0, 9e5),
    "pl_long_hovers.toml": _hovers(150, 5000.0),  # each by default 2 x 5000 s + 300 s: 49 exceed 5e5 s
    "pl_deep.toml": "[envelope]\nbottom = 200.0\n[[legs]]\nkind = \"descend\"\ndepth = 150.0\n",
    # parameter sets legal key by key: a water column without water below 102.5 m, a hull crushed
    # at 10 km, and magnitudes no vehicle has
    "pp_gradient.toml": _param("density_gradient = 0.0 ", "density_gradient = -10.0 "),
    "pp_compressible.toml": _param("compressibility = 0.0 ", "compressibility = 1e-7 "),
    "pp_kd_huge.toml": _param("KD0 = 6.056", "KD0 = 1e300"),
    "pp_displaced_huge.toml": _param("displaced_mass = 75.08", "displaced_mass = 1e300"),
    "pp_rho_tiny.toml": _param("rho = 1025.0", "rho = 1e-300"),
    "pp_rho_denormal.toml": _param("rho = 1025.0", "rho = 5e-324"),
    "pp_displaced_1e6.toml": _param("displaced_mass = 75.08", "displaced_mass = 1e6"),
    # settings whose cost is past a limit
    "ss_horizon.toml": "[mpc]\nhorizon = 1000\n",
    "ss_long_mission.toml": "[mission]\nmax_duration = 1e6\n",
    "ss_fast_sample.toml": "[mpc]\nsample_time = 0.001\n",
    "ss_surface.toml": "[mission]\nsurface_depth = -10.0\n",
    # campaigns of such plans
    "cq_plan_timeout.toml": CAMPAIGN.replace("cycles = 1\nshallow_depth = 2.0\ndeep_depth = 6.0",
                                             'kind = "plan"\nplan = "pl_hover_timeout.toml"'),
    "cq_plan_top.toml": CAMPAIGN.replace("cycles = 1\nshallow_depth = 2.0\ndeep_depth = 6.0",
                                         'kind = "plan"\nplan = "pl_top_above.toml"'),
    "cq_plan_gradient.toml": CAMPAIGN.replace("cycles = 1\nshallow_depth = 2.0\ndeep_depth = 6.0",
                                              'kind = "plan"\nplan = "pl_deep.toml"').replace(
        "[faults]", "[uncertain.environment]\ndensity_gradient = {distribution = \"uniform\", low = -10.0, "
                    "high = 0.0}\n[faults]"),
})
HUGE_LEGS = "'legs' may hold at most 200 legs (each leg's phases are trimmed and get their own QP before the run). " \
            "Got 5000 instead."
TIMEOUT = "legs[0] (hover): 'timeout' (900000 s) brings the plan's longest duration to 900000 s, 1800000 steps"
GRADIENT = "'environment.density_gradient' = -10 kg/m^4 give a density of"

# -- mission plans, flown by 'mission' and 'cosim --plan'
for name, expected in [
    ("pl_top_above.toml", "'envelope.top' must be in [0.0, 11000.0] m. Got -10.0 instead."),
    ("pl_start_outside.toml", "'start.depth' 70 m lies outside the depth envelope [0, 60] m"),
    ("pl_start_above_top.toml", "'start.depth' 0 m lies outside the depth envelope [2, 60] m"),
    ("pl_5000_legs.toml", HUGE_LEGS),
    ("pl_hover_timeout.toml", TIMEOUT),
    ("pl_long_hovers.toml", "legs[48] (hover): 'timeout' (10300 s by default) brings the plan's longest duration"),
]:
    case(["mission", f"{{files}}/{name}", *OUT], expected)
    case(["cosim", "--fmu", "{fmu}", "--plan", f"{{files}}/{name}", *OUT], expected)
case(["mission", "{files}/pl_deep.toml", "--params", "{files}/pp_gradient.toml", *OUT],
     "it must stay positive over the depths 0 to 200 m of the plan's envelope ('envelope.bottom' 200 m)")
for name, expected in [
    ("cq_plan_timeout.toml", f"controller 'MPC': {{files}}/pl_hover_timeout.toml: {TIMEOUT}"),
    ("cq_plan_top.toml", "'envelope.top' must be in [0.0, 11000.0] m"),
    ("cq_plan_gradient.toml", "over the depths 0 to 200 m of the plan's envelope ('envelope.bottom' 200 m)"),
]:
    case(["campaign", f"{{files}}/{name}", "--out", "{out}/campaign"], expected)

# -- the water column at the depth a trim or a mission reaches
for argv in (["trim", "--glide-angle", "25", "--piston", "0.05", "--depth", "200"],
             ["trim", "--hover", "--depth", "200"],
             ["trim", "--level", "--speed", "1", "--depth", "200"],
             ["analyze", "--hover", "--depth", "200", *OUT],
             ["simulate", "--hover", "--depth", "200", "--duration", "10", *OUT]):
    case([*argv, "--params", "{files}/pp_gradient.toml"], GRADIENT)
case(["mpc", "--params", "{files}/pp_gradient.toml", "--depth", "5:150", *OUT],
     "over the depths 0 to 150 m of the mission ('mission.deep_depth' 150 m)")
case(["trim", "--hover", "--depth", "10000", "--params", "{files}/pp_compressible.toml"],
     "The hull has no volume left at")
case(["trim", "--hover", "--depth", "100", "--params", "{files}/pp_gradient.toml"],
     "no hover at 100 m")  # above 102.5 m the water is still water: the usual reason

# -- values legal one by one, absurd together: the message names the parameter
for name, expected in [("pp_kd_huge.toml", "The parameter 'hydrodynamics.KD0' = 1e+300 kg/m is of a magnitude"),
                       ("pp_displaced_huge.toml", "The parameter 'body.displaced_mass' = 1e+300 kg"),
                       ("pp_rho_tiny.toml", "The parameter 'environment.rho' = 1e-300 kg/m^3"),
                       ("pp_rho_denormal.toml", "The parameter 'environment.rho' = 4.94066e-324 kg/m^3")]:
    case(["trim", "--glide-angle", "25", "--piston", "0.05", "--params", f"{{files}}/{name}"], expected)
for name in ("pp_displaced_huge.toml", "pp_rho_tiny.toml"):
    case(["trim", "--hover", "--depth", "10", "--params", f"{{files}}/{name}"], "is of a magnitude no vehicle has")
# of magnitudes a vehicle may have, but a hull that displaces 13 300 times the vehicle's mass is never heavy
for argv, never in ((["--glide-angle", "25", "--piston", "0.05"], "heavy"), (["--hover", "--depth", "10"], "neutral")):
    case(["trim", *argv, "--params", "{files}/pp_displaced_1e6.toml"],
         f"so it is never {never}: the hull displaces 'body.displaced_mass' = 1e+06 kg at the surface against "
         "'body.static_mass' + 'body.moving_mass' = 75.08 kg")
# a failed integration: CVODES' dozen lines of warnings held back, the one line names the parameter
case(["simulate", "--duration", "20", "--params", "{files}/pp_kd_huge.toml", *OUT],
     "'hydrodynamics.KD0' = 1e+300 kg/m: of a magnitude no vehicle has")
case(["simulate", "--duration", "20", "--params", "{files}/pp_displaced_huge.toml", *OUT],
     "'body.displaced_mass' = 1e+300 kg")

# -- what a flight costs: the horizon and the mission's steps
for argv, expected in [
    (["mpc", "--horizon", "1000", *OUT], "The 'mpc.horizon' setting must be in [1, 250]. Got 1000 instead."),
    (["mpc", "--horizon", "251", *OUT], "'mpc.horizon' setting must be in [1, 250]"),
    (["mpc", "--settings", "{files}/ss_horizon.toml", *OUT], "'mpc.horizon' setting must be in [1, 250]"),
    (["cosim", "--fmu", "{fmu}", "--settings", "{files}/ss_horizon.toml", *OUT], "'mpc.horizon'"),
    (["mpc", "--settings", "{files}/ss_long_mission.toml", *OUT],
     "The 'mission.max_duration' setting must be at most 1000000 steps of 'mpc.sample_time' = 0.5 s"),
    (["mpc", "--settings", "{files}/ss_fast_sample.toml", *OUT], "'mission.max_duration' setting must be at most"),
    (["mission", str(SURVEY_PLAN_PATH), "--settings", "{files}/ss_long_mission.toml", *OUT], "'mission.max_duration'"),
    (["mpc", "--settings", "{files}/ss_surface.toml", *OUT], "'mission.surface_depth'"),
]:
    case(argv, expected)

# -- an --out below a symbolic link to nothing, refused before the flight
for argv in (["mission", str(SURVEY_PLAN_PATH)], ["mpc", "--no-baselines", "--cycles", "1"],
             ["simulate", "--duration", "5"], ["cosim", "--fmu", "{fmu}", "--cycles", "1"]):
    case([*argv, "--out", "{out}/dangling"], "--out '{out}/dangling': '{out}/dangling' is a symbolic link to")
    case([*argv, "--out", "{out}/dangling/below"], "'{out}/dangling' is a symbolic link to")
