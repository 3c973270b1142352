"""The MPC as an FMU flying the plant FMU in ``ecos simulate`` with no Python, beside the Python loop.

Builds the plant FMU and the controller FMU (the C core, the core's settings, the one-step computational
delay a fixed-step Jacobi master imposes), connects them name to name in an SSP archive, runs it with the
``ecos`` program of the ecospy wheel over a 2-cycle sawtooth, flies the same loop in Python (the plant FMU
through FMPy, the Python controller) and draws both: ``controller_fmu_loop.png`` (the README's "The
controller as an FMU"), and prints how far apart they are.

    python examples/controller_fmu.py [OUT_DIR]
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np

from controller.closed_loop import run_mission
from controller.mpc import MpcController
from controller.settings import load_settings
from fmu.controller.build import build_controller_fmu
from fmu.cosim import FmuPlant
from fmu.export import build_fmu
from fmu.ssp import Component, fmu_variables, loop_connections, write_ssp
from fmu.ssp_run import run_ecos
from plant import GliderModel, load_params
from plant.plotting import finish_figure, new_figure

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/example_controller_fmu")
out.mkdir(parents=True, exist_ok=True)
model = GliderModel(load_params("htauv"))
core_settings = str(resources.files("controller.mpc.export").joinpath("core.toml"))
settings = load_settings(core_settings, mpc={"computational_delay": "one_step"}, mission={"cycles": 2})

plant_fmu = build_fmu(model, out / "htauv.fmu", interface="cs")
mpc_fmu = build_controller_fmu(model, out / "mpc.fmu", settings=settings)

# the Python loop: the same plant FMU, the Python controller, the command acting one sample late
ctrl = MpcController(model, settings)
with FmuPlant(plant_fmu) as plant:
    python = run_mission(ctrl, plant=plant, noise=False)
stop = len(python.t) * ctrl.sample_time

# the loop with no Python: plant FMU + controller FMU in one SSP archive, run by ecos
links = loop_connections(fmu_variables(plant_fmu), fmu_variables(mpc_fmu), required=ctrl.measured)
start = dict(zip(model.state_names, map(float, ctrl.mission.initial_state())))
ssp = write_ssp(out / "loop.ssp", [Component("plant", plant_fmu, start), Component("controller", mpc_fmu)], links,
                step_size=ctrl.sample_time, stop_time=stop)
ecos, ecos_wall = run_ecos(ssp, step_size=ctrl.sample_time, stop_time=stop, folder=out / "ecos")

n = len(python.t)
theta = model.state_index("theta")
z = model.state_index("z")
d_theta = np.abs(ecos["plant.theta"][:n] - python.x[:, theta])
d_z = np.abs(ecos["plant.z"][:n] - python.x[:, z])

fig, axes = new_figure(4, 1, figsize=(9, 9.5), sharex=True)
t = python.t
axes[0].plot(t, python.x[:, z], label="Python loop (FMPy + Python MPC)")
axes[0].plot(ecos["time"][:n], ecos["plant.z"][:n], "--", label="ecos (plant FMU + controller FMU)")
axes[0].invert_yaxis()
axes[0].set_ylabel("depth z [m]")
axes[0].legend(loc="lower right")
axes[1].plot(t, np.degrees(python.x[:, theta]))
axes[1].plot(ecos["time"][:n], np.degrees(ecos["plant.theta"][:n]), "--")
axes[1].set_ylabel("pitch [deg]")
axes[2].plot(t, np.degrees(python.u[:, 0]))
axes[2].plot(ecos["time"][:n], np.degrees(ecos["controller.delta_cmd"][:n]), "--")
axes[2].set_ylabel("elevator command [deg]")
axes[3].semilogy(t, np.maximum(d_theta, 1e-12), label="|pitch difference| [rad]")
axes[3].semilogy(t, np.maximum(d_z, 1e-12), label="|depth difference| [m]")
axes[3].axhline(5e-7, color="grey", lw=0.8, ls=":", label="ecos CSV resolution (6 decimals)")
axes[3].set_ylabel("ecos - Python")
axes[3].set_xlabel("time [s]")
axes[3].legend(loc="upper right", fontsize=8)
finish_figure(fig, "2-cycle sawtooth: the controller FMU in ecos (no Python) beside the Python loop",
              out / "controller_fmu_loop.png")

print(f"{stop:g} s, {n} steps of {ctrl.sample_time:g} s: ecos {ecos_wall:.2f} s wall, the Python loop "
      f"{python.wall_time:.2f} s")
print(f"largest |ecos - Python|: pitch {d_theta.max():.1e} rad, depth {d_z.max():.1e} m")
print(f"figure in {out / 'controller_fmu_loop.png'}")
