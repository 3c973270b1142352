"""The generated C of a model's FMU: the CasADi functions and the model-specific tables.

The equations come from CasADi's C code generator only (:func:`casadi_functions`); the FMI layer in
``fmu/c`` is written once against ``fmu/c/model.h`` and reads everything model-specific (sizes, value
references, start values, parameter ranges and tunability, names) from ``model_config.h`` and
``model_config.c``, whose texts :func:`model_config` writes from the :class:`~fmu.layout.FMULayout`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import casadi as ca

from fmu.layout import VARIABLE_KINDS, FMULayout
from plant.model import GliderModel
from plant.simulate import rk4_step

_RANGE_CHECK = """/* The FMI layer indexes the state, derivative, input, output and parameter arrays by value reference
   minus the first of its kind: each range must be exactly as long as its array (else this fails to compile). */
typedef char value_reference_ranges_match_sizes[
    (VR_TIME == 0 && VR_STATE0 == 1 && VR_DERIVATIVE0 - VR_STATE0 == NX && VR_INPUT0 - VR_DERIVATIVE0 == NX
     && VR_OUTPUT0 - VR_INPUT0 == NU && VR_PARAMETER0 - VR_OUTPUT0 == NYC && VR_COUNT - VR_PARAMETER0 == NP) ? 1 : -1];

"""
"""Compile-time check in ``model_config.c`` that the value-reference macros agree with the array sizes."""


MAX_INTERNAL_STEPS_PER_DO_STEP = 1_000_000
"""Most internal RK4 steps one ``doStep`` of the FMU takes; a longer communication step is refused by the
FMU with an error (at the default step, 50 000 s of simulated time: a few seconds of computing)."""


def casadi_functions(model: GliderModel) -> list[ca.Function]:
    """The CasADi functions compiled into the FMU: ``model_f``, ``model_h``, ``model_step``, ``model_jac``.

    ``model_step(x, u, p, h)`` is :func:`plant.simulate.rk4_step`, one classical RK4 step of length
    ``h`` with ``u`` held (the very step of :func:`plant.simulate.step_function`);
    ``model_jac(x, u, p)`` is the dense Jacobian of ``(f, h)`` with respect to ``(x, u)``,
    shape (nx + ny, nx + nu).
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    h = ca.SX.sym("h")
    x_next = rk4_step(model)(x, u, p, h)
    jac = ca.densify(ca.jacobian(ca.vertcat(model.f(x, u, p), model.h(x, u, p)), ca.vertcat(x, u)))
    return [
        ca.Function("casadi_model_f", [x, u, p], [model.f(x, u, p)]),
        ca.Function("casadi_model_h", [x, u, p], [model.h(x, u, p)]),
        ca.Function("casadi_model_step", [x, u, p, h], [x_next]),
        ca.Function("casadi_model_jac", [x, u, p], [jac]),
    ]


def _c_double(v: float) -> str:
    """A C literal of a double that reads back to the same value (``INFINITY`` for inf)."""
    if math.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    return repr(float(v))


def _c_string(s: str) -> str:
    """A C string literal of ``s``."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_array(ctype: str, name: str, values: Sequence, fmt: Callable[..., str] = str) -> str:
    """The definition of a constant C array (one dummy ``0`` entry if empty: C has no empty arrays)."""
    body = ", ".join(fmt(v) for v in values) if len(values) else "0"
    size = max(len(values), 1)
    return f"const {ctype} {name}[{size}] = {{{body}}};\n"


def _value_reference_macros(lay: FMULayout) -> str:
    """``#define VR_<KIND>0 <first value reference>u`` of each kind, and ``VR_COUNT``, from the layout.

    Raises
    ------
    FMUError
        If a kind does not occupy one contiguous range in the order the FMI layer expects
        (:meth:`~fmu.layout.FMULayout.value_reference_ranges`).
    """
    ranges = lay.value_reference_ranges()
    lines = [f"#define VR_{kind.upper()}{'' if kind == 'time' else '0'} {ranges[kind][0]}u" for kind in VARIABLE_KINDS]
    lines.append(f"#define VR_COUNT {ranges[VARIABLE_KINDS[-1]][1]}u")
    return "\n".join(lines)


def model_config(model: GliderModel, lay: FMULayout, funcs: Sequence[ca.Function], *, interface: str,
                 step_size: float, token: str) -> tuple[str, str]:
    """Texts of ``model_config.h`` and ``model_config.c``: sizes, value-reference layout and tables.

    Parameters
    ----------
    model, lay
        The model and its :func:`~fmu.layout.layout`.
    funcs : sequence of casadi.Function
        The functions compiled with it (:func:`casadi_functions`): the work sizes are their largest.
    interface : {"cs", "me", "both"}
    step_size : float
        Fixed internal step of the Co-Simulation solver (s).
    token : str
        GUID (FMI 2.0) or instantiation token (FMI 3.0).

    Raises
    ------
    FMUError
        If the layout's value references are not one contiguous range per kind (see
        :func:`_value_reference_macros`).
    """
    states, inputs = lay.by_kind("state"), lay.by_kind("input")
    outputs, params = lay.by_kind("output"), lay.by_kind("parameter")
    sz = {k: max(getattr(f, f"sz_{k}")() for f in funcs) for k in ("arg", "res", "iw", "w")}
    h = f"""/* Generated by fmu.export from the '{model.params.name}' model: do not edit. */
#ifndef HTAUV_MODEL_CONFIG_H
#define HTAUV_MODEL_CONFIG_H

#define MODEL_IDENTIFIER_STRING {_c_string(lay.model_identifier)}
#define INSTANTIATION_TOKEN {_c_string(token)}
#define HAS_MODEL_EXCHANGE {int(interface in ("me", "both"))}
#define HAS_CO_SIMULATION {int(interface in ("cs", "both"))}
#define FIXED_STEP_SIZE {_c_double(step_size)}
#define MAX_INTERNAL_STEPS {MAX_INTERNAL_STEPS_PER_DO_STEP}L

#define NX {model.nx}
#define NU {model.nu}
#define NY {model.ny}
#define NP {model.n_params}
#define NYC {len(outputs)}

#define MODEL_SZ_ARG {max(sz["arg"], 1)}
#define MODEL_SZ_RES {max(sz["res"], 1)}
#define MODEL_SZ_IW {max(sz["iw"], 1)}
#define MODEL_SZ_W {max(sz["w"], 1)}

/* value references: the first of each kind; each kind's range ends where the next one starts */
{_value_reference_macros(lay)}

extern const double STATE_START[];
extern const double INPUT_START[];
extern const double PARAMETER_START[];
extern const double PARAMETER_MIN[];
extern const double PARAMETER_MAX[];
extern const int PARAMETER_MIN_OPEN[];
extern const int PARAMETER_TUNABLE[];
extern const int OUTPUT_ROW[];       /* row in the outputs of h of each calculated output */
extern const int STATE_OUTPUT_ROW[]; /* row in the outputs of h of each state, -1 if it is not an output */
extern const char *const STATE_NAMES[];
extern const char *const OUTPUT_NAMES[];
extern const char *const PARAMETER_NAMES[];

#endif /* HTAUV_MODEL_CONFIG_H */
"""
    c = "/* Generated by fmu.export: do not edit. */\n#include <math.h>\n#include \"model_config.h\"\n\n"
    c += _RANGE_CHECK
    c += _c_array("double", "STATE_START", [v.start for v in states], _c_double)
    c += _c_array("double", "INPUT_START", [v.start for v in inputs], _c_double)
    c += _c_array("double", "PARAMETER_START", [v.start for v in params], _c_double)
    c += _c_array("double", "PARAMETER_MIN", [v.minimum for v in params], _c_double)
    c += _c_array("double", "PARAMETER_MAX", [v.maximum for v in params], _c_double)
    c += _c_array("int", "PARAMETER_MIN_OPEN", [int(v.min_open) for v in params])
    c += _c_array("int", "PARAMETER_TUNABLE", [int(v.variability == "tunable") for v in params])
    c += _c_array("int", "OUTPUT_ROW", list(lay.output_rows))
    c += _c_array("int", "STATE_OUTPUT_ROW", list(lay.state_output_rows))
    c += _c_array("char *const", "STATE_NAMES", [v.name for v in states], _c_string)
    c += _c_array("char *const", "OUTPUT_NAMES", [v.name for v in outputs], _c_string)
    c += _c_array("char *const", "PARAMETER_NAMES", [v.name for v in params], _c_string)
    return h, c
