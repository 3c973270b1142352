"""The model's assumptions beyond the seed, in figures and numbers (the README's "Model and its assumptions").

    python examples/model_assumptions.py [OUT_DIR]

Writes to OUT_DIR (default ``out/model_assumptions``) and prints the numbers the README quotes:

* ``hydro_all_angles.png`` -- lift, drag and moment coefficients over every angle of attack: eqs 56-58
  up to the stall angle, blending into cross-flow drag, against the linear law extrapolated;
* ``from_rest.png`` -- the paper's set-up (suspended at rest, piston driven at its speed limit) beside
  the elevator study's default start (the zero-elevator glide), with the time outside the fitted range;
* ``water_column.png`` -- net buoyancy over depth in a stratified column with a compressible hull, and
  the 20 deg glide's speed at each depth;
* ``munk_fit.png`` -- a CFD-like table fitted with the Munk moment subtracted and kept, and the glides of
  the two fitted sets;
* ``pitch_damping.png`` -- the pitch mode's damping ratio over the glide speed, 'qV2' and 'qV' damping.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from controller.analysis.eigenmodes import modes
from plant import GliderModel, load_params
from plant.elevator_study import run_study
from plant.hydro import lift_drag_moment
from plant.hydro.fit import fit_hydro
from plant.hydro.synth import munk_moment, table_from_model
from plant.linearize import linearize_trim
from plant.params import replace_params
from plant.plotting import new_figure
from plant.trim import steady_glide

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/model_assumptions")
out.mkdir(parents=True, exist_ok=True)
params = load_params("htauv")
model = GliderModel(params)
k = model.hydro_coefficients()
h = params.hydrodynamics

# --- forces at every angle -------------------------------------------------------------------------------
alpha = np.radians(np.linspace(-180.0, 180.0, 1441))
CL, CD, CM = model.force_coefficients(alpha)
linear = {key: value for key, value in k.items() if key not in ("stall_angle", "stall_width")}
L_lin, D_lin, M_lin = lift_drag_moment(1.0, alpha, 0.0, linear)
fig, axes = new_figure(1, 3, figsize=(13, 3.8))
for ax, model_c, lin, label in zip(axes, (CL, CD, CM), (L_lin, D_lin, M_lin),
                                   ("lift CL [kg/m]", "drag CD [kg/m]", "moment CM [kg]")):
    ax.axvspan(-math.degrees(h.fit_alpha_max), math.degrees(h.fit_alpha_max), color="C2", alpha=0.15,
               label="fitted range")
    for sign in (-1, 1):
        ax.axvspan(sign * math.degrees(h.stall_angle), sign * math.degrees(h.stall_angle + h.stall_width),
                   color="C1", alpha=0.12, label="blend into cross-flow" if sign > 0 else None)
    ax.plot(np.degrees(alpha), lin, "--", color="0.5", lw=1, label="eqs 56-58 extrapolated")
    ax.plot(np.degrees(alpha), model_c, color="C0", lw=1.6, label="model")
    bound = 1.5 * np.max(np.abs(model_c))
    ax.set_ylim(-bound if label.startswith(("lift", "moment")) else -0.1 * bound, bound)
    ax.set_xlabel("angle of attack [deg]")
    ax.set_ylabel(label)
    ax.set_xticks(range(-180, 181, 60))
    ax.grid(True, alpha=0.3)
axes[0].legend(fontsize=7, loc="lower left")
fig.suptitle("htauv: hydrodynamic coefficients at every angle of attack (force = coefficient x V^2)")
fig.tight_layout()
fig.savefig(out / "hydro_all_angles.png", dpi=110)
print(f"at 90 deg: CD = KD90 = {float(CD[alpha.size * 3 // 4]):.1f} kg/m (eqs 56-58: {float(D_lin[1080]):.1f}); "
      f"CL = {float(CL[1080]):.2g} (eqs 56-58: {float(L_lin[1080]):.1f})")

# --- from rest ---------------------------------------------------------------------------------------------
runs = {start: run_study(model, piston=0.05, deflections_deg=(0.0, 10.0), duration=300.0,
                         from_rest=start == "rest") for start in ("glide", "rest")}
fig, axes = new_figure(4, 1, figsize=(8, 9), sharex=True)
for start, style in (("glide", "--"), ("rest", "-")):
    for run in (r for r in runs[start] if not r.climb):
        r = run.result
        origin = "from rest" if start == "rest" else "zero-elevator glide"
        label = f"{origin}, elevator {math.degrees(run.elevator):.0f} deg"
        axes[0].plot(r.t, np.degrees(r["alpha"]), style, label=label)
        axes[1].plot(r.t, r["V"], style)
        axes[2].plot(r.t, np.degrees(r["theta"]), style)
        axes[3].plot(r.t, r["z"], style)
        ex = r.fitted_range
        print(f"{label}: final V {r['V'][-1]:.6f} m/s, pitch {math.degrees(r['theta'][-1]):.4f} deg; "
              f"{ex.describe()}")
for ax, label in zip(axes, ("alpha [deg]", "speed [m/s]", "pitch [deg]", "depth [m]")):
    ax.set_ylabel(label)
    ax.grid(True, alpha=0.3)
axes[0].axhspan(-math.degrees(h.fit_alpha_max), math.degrees(h.fit_alpha_max), color="C2", alpha=0.15)
axes[1].axhspan(h.fit_speed_min, h.fit_speed_max, color="C2", alpha=0.15)
axes[3].invert_yaxis()
axes[3].set_xlabel("time [s]")
axes[0].legend(fontsize=7)
axes[0].set_title("dive at d_p = +5 cm: the paper's start from rest and the study's default (shaded: fitted range)")
fig.tight_layout()
fig.savefig(out / "from_rest.png", dpi=110)
for g, r in zip(runs["glide"], runs["rest"]):
    diff = max(abs(g.final()[n] - r.final()[n]) for n in ("V", "theta", "alpha"))
    print(f"{'climb' if g.climb else 'dive'} {math.degrees(g.elevator):+.0f} deg: from rest vs default, "
          f"largest difference of V, theta, alpha after 300 s {diff:.1e}")

# --- the water column --------------------------------------------------------------------------------------
columns = {
    "uniform (the seed)": {},
    "density gradient 0.005 kg/m^4": {"environment": {"density_gradient": 0.005}},
    "compressible hull 4e-10 1/Pa": {"body": {"compressibility": 4e-10}},
    "both": {"environment": {"density_gradient": 0.005}, "body": {"compressibility": 4e-10}},
}
depths = np.linspace(0.0, 200.0, 41)
fig, axes = new_figure(1, 2, figsize=(11, 4))
for label, changes in columns.items():
    m = GliderModel(replace_params(params, **changes))
    axes[0].plot([m.net_buoyancy(0.05, z) for z in depths], depths, label=label)
    speeds = [steady_glide(m, glide_angle=math.radians(20), piston=0.05, depth=z)["V"] for z in depths[::4]]
    axes[1].plot(speeds, depths[::4], "o-", ms=3, label=label)
    print(f"{label}: net buoyancy at d_p = 5 cm {m.net_buoyancy(0.05, 0.0):.4f} kg at 0 m, "
          f"{m.net_buoyancy(0.05, 50.0):.4f} kg at 50 m, {m.net_buoyancy(0.05, 200.0):.4f} kg at 200 m; "
          f"20 deg glide {speeds[0]:.4f} m/s at 0 m, "
          f"{speeds[-1]:.4f} m/s at 200 m")
for ax, label in zip(axes, ("net buoyancy m_0 at d_p = 5 cm [kg]", "speed of the 20 deg glide [m/s]")):
    ax.set_xlabel(label)
    ax.set_ylabel("depth [m]")
    ax.invert_yaxis()
    ax.grid(True, alpha=0.3)
axes[0].legend(fontsize=8)
fig.tight_layout()
fig.savefig(out / "water_column.png", dpi=110)

# --- the Munk moment in a CFD table --------------------------------------------------------------------------
V, a, d = (x.ravel() for x in np.meshgrid(np.arange(0.25, 1.5 + 1e-9, 0.25), np.radians(np.arange(-12, 12.1, 2)),
                                          np.radians([-15, -10, -5, 0, 5, 10, 15]), indexing="ij"))
table = table_from_model(model, V, a, d)
fits = {munk: fit_hydro(table, params=params, munk=munk) for munk in ("subtract", "keep")}
sets = {"generating set": params} | {f"fitted, munk '{munk}'": fit.apply_to(params) for munk, fit in fits.items()}
fig, axes = new_figure(1, 2, figsize=(11, 4))
rows = (table.V == 1.0) & (table.delta == 0.0)
axes[0].plot(np.degrees(table.alpha[rows]), table.M[rows], "ko", ms=4, label="table (CFD: viscous + Munk)")
alpha_line = np.radians(np.linspace(-12, 12, 49))
munk_line = munk_moment(model, 1.0, alpha_line)  # what the equations of motion add to M_DL
for munk, fit in fits.items():
    axes[0].plot(np.degrees(alpha_line), fit.predict(1.0, alpha_line, 0.0)[2] + munk_line,
                 label=f"model with the '{munk}' fit (its moment + Munk)")
pistons = np.linspace(0.01, 0.06, 11)
for label, p in sets.items():
    m = GliderModel(p)
    axes[1].plot(pistons * 100, [math.degrees(steady_glide(m, piston=x)["theta"]) for x in pistons], "o-", ms=3,
                 label=label)
    trim = steady_glide(m, piston=0.05)
    print(f"{label}: KM = {p.hydrodynamics.KM:.2f} kg/rad; zero-elevator glide at d_p = 5 cm: "
          f"V {trim['V']:.4f} m/s, pitch {math.degrees(trim['theta']):.2f} deg")
axes[0].set_xlabel("angle of attack [deg]")
axes[0].set_ylabel("pitching moment at 1 m/s [N m]")
axes[1].set_xlabel("piston d_p [cm]")
axes[1].set_ylabel("pitch of the zero-elevator glide [deg]")
for ax in axes:
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "munk_fit.png", dpi=110)
munk_mass = fits["subtract"].munk_mass
print(f"Munk: m_f3 - m_f1 = {munk_mass:g} kg; KM fitted {fits['subtract'].coefficients['KM']:.2f} (subtract), "
      f"{fits['keep'].coefficients['KM']:.2f} (keep); static slope dM/dalpha/V^2 = "
      f"{fits['subtract'].coefficients['KM'] + munk_mass:.1f} vs {fits['keep'].coefficients['KM'] + munk_mass:.1f}")

# --- pitch damping ------------------------------------------------------------------------------------------
speeds = np.linspace(0.15, 0.6, 10)
fig, axes = new_figure(1, 1, figsize=(6, 3.8))
for form in ("qV2", "qV"):
    m = GliderModel(replace_params(params, hydrodynamics={"damping_form": form}))
    zeta = []
    for v in speeds:
        lin = linearize_trim(m, steady_glide(m, speed=float(v), elevator=0.0))
        zeta.append(min(md.damping for md in modes(lin) if "pitch" in md.name))
    axes.plot(speeds, zeta, "o-", ms=3, label=f"damping_form '{form}'")
    at = dict(zip(np.round(speeds, 2), zeta))
    print(f"pitch damping ratio, '{form}': {at[0.2]:.3f} at 0.2 m/s, {at[0.55]:.3f} at 0.55 m/s")
axes.set_xlabel("speed of the zero-elevator glide [m/s]")
axes.set_ylabel("pitch mode damping ratio")
axes.grid(True, alpha=0.3)
axes.legend()
fig.tight_layout()
fig.savefig(out / "pitch_damping.png", dpi=110)
print(f"figures in {out}")
