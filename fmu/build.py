"""Compiling and packaging a model's FMU: compiler discovery, the shared library, the ``.fmu`` archive.

:func:`build_fmu` writes the generated C (:mod:`fmu.codegen`) next to the hand-written FMI layer of
``fmu/c`` and the FMI headers FMPy ships, compiles them with the system C compiler with warnings as
errors, and zips binary, sources, ``buildDescription.xml`` and ``modelDescription.xml``
(:mod:`fmu.model_description`) into the FMU.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import casadi as ca

from fmu.codegen import casadi_functions, model_config
from fmu.errors import FMUError
from fmu.layout import FMULayout, layout
from fmu.model_description import DEFAULT_COMMUNICATION_STEP, build_description, model_description
from plant import c_compiler
from plant.errors import OutputError, ParameterError
from plant.files import atomic_file, check_writable_folder
from plant.model import GliderModel

DEFAULT_STEP_SIZE = 0.05
"""Fixed internal step (s) of the Co-Simulation RK4 solver."""

MAX_INTERNAL_STEPS_PER_COMMUNICATION = 10_000
"""Most internal RK4 steps per communication step a build may ask for (at the default experiment's step)."""

MIN_STEP_SIZE = DEFAULT_COMMUNICATION_STEP / MAX_INTERNAL_STEPS_PER_COMMUNICATION
"""Smallest fixed internal step (s) :func:`build_fmu` accepts."""

FMI_VERSIONS = (2, 3)
INTERFACES = ("cs", "me", "both")

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror")
"""Flags of the export-time compilation (warnings are errors)."""

GENERATED_CFLAGS = ("-Wno-unused-parameter",)
"""Extra flag for the CasADi-generated file only."""

HAND_WRITTEN_SOURCES = ("model.h", "model.c", "instance.h", "instance.c")
FMI_SOURCES = {2: "fmi2Functions.c", 3: "fmi3Functions.c"}
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
COMPILED_SOURCES = ("model_config.c", "model_casadi.c", "model.c", "instance.c")
"""C files compiled into every binary (generated, then hand-written), before the FMI front end's files."""

FMI_COMMON_HEADER = "fmi_common.h"
FMI_COMMON_SOURCES = {2: ("fmi_common.c", "fmi2_common.c"), 3: ("fmi_common.c", "fmi3_common.c")}
"""The FMI front end the plant FMU and the controller FMUs share (``fmu/c``), compiled into each of them."""


def find_compiler(compiler: str | None = None) -> str:
    """Path of the C compiler (:func:`plant.c_compiler.find_compiler`).

    Raises
    ------
    FMUError
        If no C compiler is found.
    """
    try:
        return c_compiler.find_compiler(compiler)
    except c_compiler.CompilerNotFound as exc:
        raise FMUError(str(exc)) from None


def c_source_dir() -> Path:
    """Directory of the hand-written FMI layer (``fmu/c``)."""
    return Path(__file__).resolve().parent / "c"


def copy_fmi_common(folder: Path, fmi_version: int) -> list[str]:
    """Copy the shared FMI front end of one FMI version into an FMU's ``sources`` folder.

    Returns
    -------
    list of str
        The C files to compile (and to list in the model and build descriptions).
    """
    for name in (FMI_COMMON_HEADER, *FMI_COMMON_SOURCES[fmi_version]):
        shutil.copyfile(c_source_dir() / name, folder / name)
    return list(FMI_COMMON_SOURCES[fmi_version])


def fmi_header_dir() -> Path:
    """Directory of the FMI 2.0 and 3.0 headers shipped with FMPy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi3Functions.h").is_file():
        raise FMUError(f"the FMI headers were not found in the FMPy package (expected {path})")
    return path


def binary_dir(fmi_version: int) -> str:
    """Platform folder under ``binaries/`` (``linux64`` in FMI 2.0, ``x86_64-linux`` in FMI 3.0)."""
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def _library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension


def compile_binary(source_dir: Path, sources: Sequence[str], output: Path, compiler: str | None = None) -> None:
    """Compile the FMU's shared library with warnings as errors.

    Each source is compiled with :data:`CFLAGS`; the CasADi-generated file additionally with
    :data:`GENERATED_CFLAGS` (its functions keep CasADi's uniform signature, whose work arguments
    are unused in pure-SX functions).

    Raises
    ------
    FMUError
        If no compiler is found or compilation fails (the message carries the compiler's output).
    """
    cc = find_compiler(compiler)
    output.parent.mkdir(parents=True, exist_ok=True)
    objects = []
    with tempfile.TemporaryDirectory(prefix="htauv_obj_") as tmp:
        for name in sources:
            obj = Path(tmp) / (Path(name).stem + ".o")
            extra = GENERATED_CFLAGS if name == "model_casadi.c" else ()
            _run([cc, *CFLAGS, *extra, "-c", f"-I{source_dir}", "-DCASADI_SYMBOL_EXPORT=", "-o", str(obj),
                  str(source_dir / name)])
            objects.append(str(obj))
        _run([cc, "-shared", "-o", str(output), *objects, "-lm"])
    _check_library(output, cc)


def _check_library(output: Path, compiler: str) -> None:
    """The linker's output must exist and be a shared library (ELF, Mach-O or PE), not an empty file."""
    magics = (b"\x7fELF", b"\xcf\xfa\xed\xfe", b"\xce\xfa\xed\xfe", b"\xca\xfe\xba\xbe", b"MZ")
    head = output.read_bytes()[:4] if output.is_file() else b""
    if not any(head.startswith(m) for m in magics):
        found = "no file" if not output.is_file() else f"a file of {output.stat().st_size} bytes that is no library"
        raise FMUError(f"the C compiler '{compiler}' exited successfully but produced {found} "
                       f"(expected the shared library {output.name}); name a working compiler with --cc or CC")


def _run(cmd: list[str]) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise FMUError(f"cannot run the C compiler '{cmd[0]}': {exc.strerror or exc}") from None
    if proc.returncode != 0:
        raise FMUError(f"compiling the FMU failed (exit {proc.returncode}): {' '.join(cmd)}\n{proc.stderr.strip()}")


def _token(model: GliderModel, lay: FMULayout, fmi_version: int, interface: str, step_size: float) -> str:
    """GUID / instantiation token: a hash of everything that makes two FMUs of one model differ."""
    digest = hashlib.sha256()
    digest.update(repr((lay.model_identifier, fmi_version, interface, step_size, model.hydrodynamics,
                        [(v.name, v.vr, v.causality, v.variability, v.start) for v in lay.variables])).encode())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def _check_options(fmi_version: int, interface: str, step_size: float) -> None:
    if fmi_version not in FMI_VERSIONS:
        raise ParameterError(f"The 'fmi_version' must be 2 or 3. Got {fmi_version!r} instead.")
    if interface not in INTERFACES:
        raise ParameterError(f"The 'interface' must be one of {', '.join(INTERFACES)}. Got {interface!r} instead.")
    if isinstance(step_size, bool) or not (isinstance(step_size, (int, float)) and math.isfinite(step_size)
                                           and step_size > 0):
        raise ParameterError(f"The 'step_size' must be a positive number of seconds. Got {step_size!r} instead.")
    if step_size < MIN_STEP_SIZE:
        raise ParameterError(f"The 'step_size' must be at least {MIN_STEP_SIZE:g} s: a smaller step takes more than "
                             f"{MAX_INTERNAL_STEPS_PER_COMMUNICATION} internal RK4 steps per "
                             f"{DEFAULT_COMMUNICATION_STEP:g} s communication step. Got {step_size!r} instead.")


def build_fmu(model: GliderModel, path: str | Path, *, fmi_version: int = 2, interface: str = "both",
              step_size: float = DEFAULT_STEP_SIZE, x0: Sequence[float] | None = None,
              u0: Sequence[float] | None = None, tunable: Iterable[str] | None = None,
              model_identifier: str | None = None, compiler: str | None = None) -> Path:
    """Generate, compile and package the FMU of a model.

    Parameters
    ----------
    model : GliderModel
    path : str or Path
        The ``.fmu`` file to write (its folder is created).
    fmi_version : {2, 3}
    interface : {"cs", "me", "both"}
        Co-Simulation, Model Exchange, or both in one FMU.
    step_size : float
        Fixed internal RK4 step of Co-Simulation (s); a communication step that is not a multiple of it
        ends with one shorter step.
    x0, u0 : array_like, optional
        Start values of the states (nx,) and inputs (nu,), SI units; default :func:`~fmu.layout.default_start`.
    tunable : iterable of str, optional
        Parameters that may change after initialisation; default those the parameter metadata marks
        tunable (:func:`~fmu.layout.is_tunable`).
    model_identifier : str, optional
        C identifier (file name of the binary); default the parameter set's name.
    compiler : str, optional
        C compiler; default ``$CC`` or cc/gcc/clang on PATH.

    Returns
    -------
    Path
        The written FMU.

    Raises
    ------
    ParameterError
        For bad options.
    FMUError
        If no C compiler is found or compilation fails.
    """
    _check_options(fmi_version, interface, step_size)
    find_compiler(compiler)
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError(f"The output file must end in '.fmu'. Got {str(path)!r} instead.")
    if path.is_dir():
        raise OutputError(f"'{path}' is a folder; cannot write the FMU there")
    check_writable_folder(path.parent, "the FMU's folder")
    lay = layout(model, x0=x0, u0=u0, tunable=tunable, model_identifier=model_identifier)
    token = _token(model, lay, fmi_version, interface, float(step_size))
    funcs = casadi_functions(model)
    sources = [*COMPILED_SOURCES, *FMI_COMMON_SOURCES[fmi_version], FMI_SOURCES[fmi_version]]

    with tempfile.TemporaryDirectory(prefix="htauv_fmu_") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for name in HAND_WRITTEN_SOURCES + (FMI_SOURCES[fmi_version],):
            shutil.copyfile(c_source_dir() / name, src / name)
        copy_fmi_common(src, fmi_version)
        for name in FMI_HEADERS[fmi_version]:
            shutil.copyfile(fmi_header_dir() / name, src / name)
        header, body = model_config(model, lay, funcs, interface=interface, step_size=float(step_size), token=token)
        (src / "model_config.h").write_text(header)
        (src / "model_config.c").write_text(body)
        gen = ca.CodeGenerator("model_casadi.c", {"with_header": True, "casadi_real": "double",
                                                  "casadi_int": "long long int"})
        for f in funcs:
            gen.add(f)
        gen.generate(str(src) + os.sep)
        (src / "buildDescription.xml").write_bytes(build_description(lay, sources))
        library = root / "binaries" / binary_dir(fmi_version) / (lay.model_identifier + _library_suffix())
        compile_binary(src, sources, library, compiler)
        (root / "modelDescription.xml").write_bytes(
            model_description(model, lay, fmi_version=fmi_version, interface=interface, step_size=float(step_size),
                              token=token, sources=sources))
        with atomic_file(path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    zf.write(file, file.relative_to(root).as_posix())
    return path
