"""Building the controller FMU: the exported MPC core, the block's FMI layer, one self-contained binary.

:func:`build_controller_fmu` exports the core (:func:`fmu.controller.core.export_core`) next to the
hand-written FMI layer of ``fmu/controller/c``, the FMI front end it shares with the plant FMU
(:func:`fmu.build.copy_fmi_common`) and the FMI headers FMPy ships, compiles the project's own C
with warnings as errors and the generated solver and navigation code with relaxed warnings (each with the
core's flags: no floating-point contraction, so the products are the Python controller's), and zips binary, sources,
``buildDescription.xml``, ``modelDescription.xml`` and the solver's licence into the FMU. The binary links
only the C library and libm: no Python.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from controller.mpc.export.build import GENERATED_CFLAGS as CORE_GENERATED_CFLAGS
from controller.mpc.export.build import STRICT_CFLAGS as CORE_CFLAGS
from fmu.build import CFLAGS, _check_library, binary_dir, copy_fmi_common, find_compiler, fmi_header_dir
from fmu.controller.core import CoreDescription, export_core
from fmu.controller.description import block_config, build_description, model_description, mpc_description
from fmu.controller.layout import BlockLayout, layout
from fmu.errors import FMUError
from plant.errors import OutputError, ParameterError
from plant.files import atomic_file, check_writable_folder
from plant.model import GliderModel

FMI_VERSIONS = (2, 3)

MODEL_IDENTIFIER = "htauv_mpc"
"""The controller FMU's model identifier (the binary's name)."""

LAYER_CFLAGS = (*CFLAGS, "-ffp-contract=off")
"""Flags of the block's FMI layer: the plant FMU's (warnings as errors), no floating-point contraction."""

BLOCK_SOURCES = ("block.h", "block.c", "block_model.h", "mpc_block.c")
FMI_LAYER = {2: "block_fmi2.c", 3: "block_fmi3.c"}
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}


def block_source_dir() -> Path:
    """Directory of the block's hand-written FMI layer (``fmu/controller/c``)."""
    return Path(__file__).resolve().parent / "c"


def _token(core: CoreDescription, lay: BlockLayout, fmi_version: int, folder: Path) -> str:
    """GUID / instantiation token: a hash of the variables and of every source compiled in."""
    digest = hashlib.sha256(repr((fmi_version, [(v.name, v.vr, v.kind, v.start) for v in lay.variables])).encode())
    for name in sorted((*core.sources, *core.generated_sources)):
        digest.update((folder / name).read_bytes())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def _compile(cc: str, folder: Path, groups: Sequence[tuple[Sequence[str], Sequence[str]]], includes: Sequence[str],
             output: Path) -> None:
    """Compile ``(flags, files)`` groups (files relative to ``folder``) and link them into ``output``.

    Every symbol but the FMI functions is hidden, so the core's names cannot clash with another FMU's in
    one process.
    """
    flags = [f"-I{folder / d}" for d in ("", *includes)]
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="htauv_obj_") as tmp:
        objects = []
        jobs = [(opts, name) for opts, names in groups for name in names]
        for k, (opts, name) in enumerate(jobs):
            obj = Path(tmp) / f"{k}_{Path(name).stem}.o"
            _run([cc, *opts, "-fvisibility=hidden", *flags, "-c", "-o", str(obj), str(folder / name)])
            objects.append(str(obj))
        _run([cc, "-shared", "-o", str(output), *objects, "-lm"])
    _check_library(output, cc)


def _run(cmd: list[str]) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise FMUError(f"cannot run the C compiler '{cmd[0]}': {exc.strerror or exc}") from None
    if proc.returncode != 0:
        raise FMUError(f"compiling the controller FMU failed (exit {proc.returncode}): {' '.join(cmd)}\n"
                       f"{proc.stderr.strip()}")


def build_controller_fmu(model: GliderModel, path: str | Path, *, settings: Any = None, mission: Any = None,
                         fmi_version: int = 2, compiler: str | None = None) -> Path:
    """Generate, compile and package the Co-Simulation FMU of the MPC.

    Parameters
    ----------
    model : GliderModel
        The controller's model (its parameter set names the plant FMU's signals).
    path : str or Path
        The ``.fmu`` file to write.
    settings : controller.settings.Settings, optional
        Default the shipped settings; what the core cannot bake is refused naming the setting.
    mission : optional
        The mission whose phases are baked (default the settings' sawtooth).
    fmi_version : {2, 3}
    compiler : str, optional
        C compiler; default ``$CC`` or cc/gcc/clang on PATH.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        For bad options or settings the core cannot bake.
    FMUError
        If no compiler is found, the core generator is missing, or compilation fails.
    """
    if fmi_version not in FMI_VERSIONS:
        raise ParameterError(f"The 'fmi_version' must be 2 or 3. Got {fmi_version!r} instead.")
    cc = find_compiler(compiler)
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError(f"The output file must end in '.fmu'. Got {str(path)!r} instead.")
    if path.is_dir():
        raise OutputError(f"'{path}' is a folder; cannot write the FMU there")
    check_writable_folder(path.parent, "the FMU's folder")
    with tempfile.TemporaryDirectory(prefix="htauv_mpc_fmu_") as tmp:
        root = Path(tmp)
        src = root / "sources"
        core = export_core(model, src, settings=settings, mission=mission)
        for name in (*BLOCK_SOURCES, FMI_LAYER[fmi_version]):
            shutil.copyfile(block_source_dir() / name, src / name)
        shutil.copyfile(block_source_dir() / "mpc_block_data.h", src / "block_data.h")
        common = copy_fmi_common(src, fmi_version)
        for name in FMI_HEADERS[fmi_version]:
            shutil.copyfile(fmi_header_dir() / name, src / name)
        lay = layout(core, MODEL_IDENTIFIER)
        token = _token(core, lay, fmi_version, src)
        header, body = block_config(lay, token, sample_time=core.sample_time, include="htauv_mpc_config.h")
        (src / "block_config.h").write_text(header)
        (src / "block_config.c").write_text(body)
        layer = ["block_config.c", "block.c", "mpc_block.c", *common, FMI_LAYER[fmi_version]]
        groups = ((CORE_CFLAGS, core.sources), (CORE_GENERATED_CFLAGS, core.generated_sources), (LAYER_CFLAGS, layer))
        library = root / "binaries" / binary_dir(fmi_version) / (MODEL_IDENTIFIER + _suffix())
        _compile(cc, src, groups, core.include_dirs, library)
        compiled = [*core.sources, *core.generated_sources, *layer]
        (src / "buildDescription.xml").write_bytes(build_description(lay, compiled, core.include_dirs))
        if mission is None:
            from controller.settings import load_settings

            stop = float((settings if settings is not None else load_settings()).mission.max_duration)
        else:
            stop = float(mission.max_duration)
        (root / "modelDescription.xml").write_bytes(
            model_description(lay, fmi_version=fmi_version, token=token, sources=compiled, stop_time=stop,
                              sample_time=core.sample_time, description=mpc_description(core, model.params.name)))
        licences = root / "documentation" / "licenses"
        licences.mkdir(parents=True)
        for file in core.licences:
            shutil.copyfile(file, licences / file.name)
        with atomic_file(path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    zf.write(file, file.relative_to(root).as_posix())
    return path


def _suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension
