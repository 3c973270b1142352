"""One-sample maps of the glide model: the RK4 step (written once) and the CVODES step.

:func:`rk4_step` is the classical fourth-order Runge-Kutta step of symbolic length ``h``, built from
``model.f``; :func:`step_function` composes it into the fixed-step map of one sample, and the FMU
exports it as its Co-Simulation step (:mod:`fmu.codegen`), so "FMU vs CasADi RK4" compares one
step with itself, compiled and interpreted.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import weakref
from collections.abc import Sequence

import casadi as ca

from plant.errors import ParameterError, SolverError
from plant.model import GliderModel
from plant.validate import check_positive

DEFAULT_RTOL = 1e-8
"""Relative tolerance of the CVODES integrator."""
DEFAULT_ATOL = 1e-10
"""Absolute tolerance of the CVODES integrator."""

METHODS = ("cvodes", "rk4")
"""Integrators of :func:`step_function` and :func:`plant.simulate.simulate`."""


def rk4_step(model: GliderModel, elevator_side: int = 0) -> ca.Function:
    """``x_next = rk4_step(x, u, p, h)``: one classical RK4 step of ``h`` seconds with ``u`` held.

    Pure SX expressions of ``model.f``, so the step can be generated as C code; shapes (nx,),
    (nu,), (n_params,), scalar -> (nx,). With ``elevator_side`` (+1, -1) the step is built on
    ``model.f_side``: the same values, and its Jacobian at ``delta = 0`` is that side's.
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    h = ca.SX.sym("h")

    def f(xk: ca.SX) -> ca.SX:
        return model.f_side(xk, u, p, elevator_side) if elevator_side else model.f(xk, u, p)

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4_step", [x, u, p, h], [x_next], ["x", "u", "p", "h"], ["x_next"])


def integrator(model: GliderModel, t_out: Sequence[float], method: str, rtol: float, atol: float) -> ca.Function:
    """CasADi integrator of ``model.f`` from 0 to the output times ``t_out`` (s) with ``u`` held."""
    x = ca.MX.sym("x", model.nx)
    u = ca.MX.sym("u", model.nu)
    p = ca.MX.sym("p", model.n_params)
    dae = {"x": x, "u": u, "p": p, "ode": model.f(x, u, p)}
    if method == "cvodes":
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000}
    elif method == "rk4":
        opts = {"number_of_finite_elements": 4}
        method = "rk"
    else:
        raise ParameterError(f"The 'method' argument must be 'cvodes' or 'rk4'. Got {method!r} instead.")
    return ca.integrator("sim", method, dae, 0.0, list(t_out), opts)


def step_function(model: GliderModel, dt: float, *, method: str = "cvodes", rtol: float = DEFAULT_RTOL,
                  atol: float = DEFAULT_ATOL, substeps: int = 10, elevator_side: int = 0) -> ca.Function:
    """The one-sample map ``x_next = F(x, u, p)`` over ``dt`` seconds with ``u`` held.

    ``method="rk4"`` gives ``substeps`` steps of :func:`rk4_step` of ``dt / substeps`` each (pure SX
    expressions, suitable for C code generation; ``elevator_side`` as in :func:`rk4_step`);
    ``"cvodes"`` the variable-step BDF integrator.
    """
    check_positive("dt", dt, "seconds")
    if method == "rk4":
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError(f"The 'substeps' argument must be a positive integer. Got {substeps!r} instead.")
        one = rk4_step(model, elevator_side)
        x = ca.SX.sym("x", model.nx)
        u = ca.SX.sym("u", model.nu)
        p = ca.SX.sym("p", model.n_params)
        h = dt / substeps
        xk = x
        for _ in range(substeps):
            xk = one(xk, u, p, h)
        return ca.Function("step", [x, u, p], [xk], ["x", "u", "p"], ["x_next"])
    F = integrator(model, [dt], method, rtol, atol)
    xm = ca.MX.sym("x", model.nx)
    um = ca.MX.sym("u", model.nu)
    pm = ca.MX.sym("p", model.n_params)
    return ca.Function("step", [xm, um, pm], [F(x0=xm, u=um, p=pm)["xf"]], ["x", "u", "p"], ["x_next"])


_COMPILED: dict[tuple[str, float, int], ca.Function] = {}
"""The compiled maps by model structure (:func:`structure_key`), sample time and step count."""

_STRUCTURE: weakref.WeakKeyDictionary[GliderModel, str] = weakref.WeakKeyDictionary()


def structure_key(model: GliderModel) -> str:
    """A fingerprint of the model's equations (its RK4 step and its outputs), independent of the
    parameter values, which every map takes as an input: models built from parameter sets that differ
    only in values (e.g. the runs of a campaign) share one compiled map; a different form
    (``damping_form``, a thruster, a density table) gives another."""
    if model not in _STRUCTURE:
        text = rk4_step(model).serialize() + model.h.serialize()
        _STRUCTURE[model] = hashlib.sha256(text.encode()).hexdigest()
    return _STRUCTURE[model]


JIT_FLAGS = ("-O2", "-fno-semantic-interposition")
"""C compiler flags of the compiled maps. In a shared library the generated code's helper functions
(``fmin``, ``fmax``, ...) are exported symbols, which the compiler may neither inline nor call directly
unless told that no other library replaces them: a 3600 s mission's plant takes 38 us a sample
instead of 52 (the same results to the bit). A compiler without the second flag gets ``-O2`` alone."""


def compiled_step_map(model: GliderModel, dt: float, substeps: int) -> ca.Function:
    """:func:`step_function`'s RK4 map compiled to machine code (CasADi's JIT with the system C
    compiler): ``substeps`` steps of :func:`rk4_step` of ``dt / substeps`` in one compiled loop.

    Built once per model structure (:func:`structure_key`), sample time and step count in a process.

    Raises
    ------
    SolverError
        If no C compiler is found or the compilation fails.
    """
    key = (structure_key(model), float(dt), int(substeps))
    if key not in _COMPILED:
        one = rk4_step(model)
        x = ca.SX.sym("x", model.nx)
        u = ca.SX.sym("u", model.nu)
        p = ca.SX.sym("p", model.n_params)
        step = ca.Function("rk4_fixed", [x, u, p], [one(x, u, p, dt / substeps)])
        # the states after each step, shape (nx, substeps); u and p the same at every step
        steps = step.mapaccum("rk4_steps", substeps, [0], [0])
        X, U, P = ca.MX.sym("x", model.nx), ca.MX.sym("u", model.nu), ca.MX.sym("p", model.n_params)
        failure = ""
        for flags in (list(JIT_FLAGS), list(JIT_FLAGS[:1])):
            try:
                _COMPILED[key] = ca.Function(
                    "step", [X, U, P], [steps(X, U, P)[:, -1]], ["x", "u", "p"], ["x_next"],
                    {"jit": True, "compiler": "shell", "jit_cleanup": True,
                     # the generated C and the library in the temporary folder, not the caller's
                     # working folder
                     "jit_options": {"flags": flags, "verbose": False,
                                     "directory": tempfile.gettempdir() + os.sep}})
                break
            except RuntimeError as exc:
                failure = " ".join(str(exc).split())[:300]
        else:
            raise SolverError(f"compiling the plant's RK4 step failed (a C compiler is needed for "
                              f"'compiled'): {failure}")
    return _COMPILED[key]
