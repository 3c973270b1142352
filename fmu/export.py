"""Export a :class:`~plant.model.GliderModel` as a standalone native FMU (FMI 2.0 or 3.0, CS and/or ME).

The equations come from CasADi's C code generator only: the right-hand side ``f``, the outputs ``h``,
one Runge-Kutta (RK4) step of symbolic length for Co-Simulation, and the dense Jacobian of ``(f, h)``
with respect to ``(x, u)`` for directional derivatives. The FMI layer in ``fmu/c`` is hand-written once
against the small interface of ``fmu/c/model.h``; the model-specific tables it needs (sizes, value
references, start values, parameter ranges, names) are generated from the model's names, units
and parameter metadata, as is ``modelDescription.xml``. Everything is compiled with the system C compiler
with warnings as errors, and the sources and ``buildDescription.xml`` are shipped inside the FMU.

This module is the public entry point; the work is done in

* :mod:`fmu.layout` -- the FMU variables: value references, causality, start values, ranges, tunability;
* :mod:`fmu.model_description` -- ``modelDescription.xml`` and ``buildDescription.xml``;
* :mod:`fmu.codegen` -- the CasADi functions and the C tables of ``model_config.h`` / ``.c``;
* :mod:`fmu.build` -- compiler discovery, compilation and packaging (:func:`build_fmu`).
"""

from fmu.build import (
                       CFLAGS,
                       COMPILED_SOURCES,
                       DEFAULT_STEP_SIZE,
                       FMI_HEADERS,
                       FMI_SOURCES,
                       FMI_VERSIONS,
                       GENERATED_CFLAGS,
                       HAND_WRITTEN_SOURCES,
                       INTERFACES,
                       MAX_INTERNAL_STEPS_PER_COMMUNICATION,
                       MIN_STEP_SIZE,
                       binary_dir,
                       build_fmu,
                       c_source_dir,
                       compile_binary,
                       find_compiler,
                       fmi_header_dir,
)
from fmu.codegen import MAX_INTERNAL_STEPS_PER_DO_STEP, casadi_functions, model_config
from fmu.layout import (
                       DEFAULT_GLIDE_ANGLE_DEG,
                       VARIABLE_KINDS,
                       FMULayout,
                       Variable,
                       default_start,
                       derivative_unit,
                       is_tunable,
                       layout,
                       parse_unit,
                       steady_dive_start,
)
from fmu.model_description import DEFAULT_COMMUNICATION_STEP, DEFAULT_STOP_TIME, build_description, model_description

__all__ = [
                       "CFLAGS",
                       "COMPILED_SOURCES",
                       "DEFAULT_COMMUNICATION_STEP",
                       "DEFAULT_GLIDE_ANGLE_DEG",
                       "DEFAULT_STEP_SIZE",
                       "DEFAULT_STOP_TIME",
                       "FMI_HEADERS",
                       "FMI_SOURCES",
                       "FMI_VERSIONS",
                       "GENERATED_CFLAGS",
                       "HAND_WRITTEN_SOURCES",
                       "INTERFACES",
                       "MAX_INTERNAL_STEPS_PER_COMMUNICATION",
                       "MAX_INTERNAL_STEPS_PER_DO_STEP",
                       "MIN_STEP_SIZE",
                       "VARIABLE_KINDS",
                       "FMULayout",
                       "Variable",
                       "binary_dir",
                       "build_description",
                       "build_fmu",
                       "c_source_dir",
                       "casadi_functions",
                       "compile_binary",
                       "default_start",
                       "derivative_unit",
                       "find_compiler",
                       "fmi_header_dir",
                       "is_tunable",
                       "layout",
                       "model_config",
                       "model_description",
                       "parse_unit",
                       "steady_dive_start",
]
