"""Wall time to simulate 3600 s of gliding: CasADi CVODES vs scipy solve_ivp on the same CasADi function.

The run is a steady 25 deg HTAUV dive whose elevator command changes every
60 s (a piecewise-constant table, 1 s output grid). Both integrators use the
same tolerances (rtol 1e-8, atol 1e-10); solve_ivp uses BDF with the exact
CasADi Jacobian and integrates segment by segment so that each sees a smooth
right-hand side. Prints median and min over repeats and the ratio.

    python benchmarks/bench_simulate.py [--repeats N]
"""

from __future__ import annotations

import argparse
import math
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from plant import GliderModel, load_params
from plant.simulate import simulate
from plant.trim import steady_glide

DURATION = 3600.0
SEGMENT = 60.0
RTOL, ATOL = 1e-8, 1e-10


def scenario(model):
    trim = steady_glide(model, glide_angle=math.radians(25), piston=0.05, depth=50.0)
    t = np.arange(0.0, DURATION + 0.5, 1.0)
    u = np.tile(trim.u, (t.size, 1))
    rng = np.random.default_rng(0)
    for k0 in range(0, t.size, int(SEGMENT)):
        u[k0:k0 + int(SEGMENT), 0] = trim.u[0] + rng.uniform(-0.05, 0.05)
    return trim.x, t, u


def run_casadi(model, x0, t, u):
    return simulate(model, x0, t, u, rtol=RTOL, atol=ATOL, stop_at_surface=False).x[-1]


def run_scipy(model, x0, t, u):
    x = ca.SX.sym("x", model.nx)
    uu = ca.SX.sym("u", model.nu)
    f = ca.Function("f", [x, uu], [model.f(x, uu, model.p0)])
    jac = ca.Function("J", [x, uu], [ca.jacobian(model.f(x, uu, model.p0), x)])
    xk = x0.copy()
    step = int(SEGMENT)
    for k0 in range(0, t.size - 1, step):
        k1 = min(k0 + step, t.size - 1)
        uk = u[k0]
        sol = solve_ivp(lambda _t, y, uk=uk: np.asarray(f(y, uk)).ravel(), (t[k0], t[k1]), xk, method="BDF",
                        t_eval=t[k0:k1 + 1], rtol=RTOL, atol=ATOL, jac=lambda _t, y, uk=uk: np.asarray(jac(y, uk)))
        xk = sol.y[:, -1]
    return xk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    model = GliderModel(load_params("htauv"))
    x0, t, u = scenario(model)
    run_casadi(model, x0, t, u)  # warm-up (builds the integrator once)
    times = {"casadi cvodes": [], "scipy solve_ivp BDF": []}
    finals = {}
    for _ in range(args.repeats):
        for name, fn in (("casadi cvodes", run_casadi), ("scipy solve_ivp BDF", run_scipy)):
            t0 = time.perf_counter()
            finals[name] = fn(model, x0, t, u)
            times[name].append(time.perf_counter() - t0)
    ref = np.median(times["casadi cvodes"])
    diff = np.abs(finals["casadi cvodes"] - finals["scipy solve_ivp BDF"]).max()
    print(f"3600 s of gliding, 1 s output grid, elevator command changes every {SEGMENT:g} s, "
          f"{args.repeats} repeats, side by side")
    print(f"{'integrator':<22} {'median [s]':>11} {'min [s]':>9} {'ratio':>7}")
    for name, values in times.items():
        print(f"{name:<22} {np.median(values):11.4f} {np.min(values):9.4f} {np.median(values) / ref:7.1f}")
    print(f"max |final state difference| = {diff:.2e}; target: casadi median < 0.5 s "
          f"({'met' if ref < 0.5 else 'NOT met'})")


if __name__ == "__main__":
    main()
