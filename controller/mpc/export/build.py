"""The C core's source tree from a controller, and its shared library for the Python controller's ``"c"``
backend (built with the system compiler into a cache folder, once per distinct source tree).

Layout of a source tree::

    htauv_mpc.h, htauv_mpc_internal.h, htauv_mpc.c     the core (shipped, -Wall -Wextra -Werror clean)
    htauv_mpc_config.h, htauv_mpc_data.c               the tables (generated)
    htauv_mpc_nav.c                                    the navigation outputs (CasADi generated)
    osqp/                                              OSQP's generated code: src/, inc/, one workspace
                                                       per phase and its per-instance regions
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from controller.mpc.export.solver import OSQP_DIR, generate_solvers, navigation_source, state_source
from controller.mpc.export.tables import MAX_MEASUREMENTS, config_header, data_source
from plant.c_compiler import find_compiler
from plant.errors import ParameterError, SolverError

if TYPE_CHECKING:
    from controller.mpc.controller import MpcController
    from controller.settings import Settings

CORE_FILES = ("htauv_mpc.h", "htauv_mpc_internal.h", "htauv_mpc.c")
"""The core's own files (package data beside this module)."""

STRICT_CFLAGS = ("-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror")
"""The core's own C and its generated tables. No floating-point contraction: the products and sums
stay those of the Python controller."""

GENERATED_CFLAGS = ("-std=c99", "-O2", "-fPIC", "-ffp-contract=off", "-w")
"""OSQP's and CasADi's generated code: their warnings are theirs."""


@dataclass(frozen=True)
class CoreSources:
    """A written source tree.

    Attributes
    ----------
    folder : Path
    strict, generated : list of str
        The C files to compile with :data:`STRICT_CFLAGS` and with :data:`GENERATED_CFLAGS`, relative to
        ``folder``.
    """

    folder: Path
    strict: list[str]
    generated: list[str]

    @property
    def include_dirs(self) -> list[Path]:
        osqp = self.folder / OSQP_DIR
        return [self.folder, osqp, osqp / "inc" / "public", osqp / "inc" / "private"]


def check_bakeable(settings: Settings) -> None:
    """Refuse the settings the C core cannot bake, naming the setting.

    Raises
    ------
    ParameterError
        For the LTV mode, a solver other than OSQP, OSQP's polishing (its generated code has none), the
        nonlinear filter time update, or more than :data:`MAX_MEASUREMENTS` measurements.
    """
    s = settings.mpc
    refusals = [("mpc.mode", s.mode, "lti", s.mode != "lti"),
                ("mpc.solver", s.solver, "osqp", s.solver != "osqp"),
                ("mpc.osqp.polishing", s.osqp.polishing, False, s.osqp.polishing),
                ("estimator.prediction", settings.estimator.prediction, "linear",
                 settings.estimator.prediction != "linear")]
    for key, got, expected, refused in refusals:
        if refused:
            raise ParameterError(f"The '{key}' setting cannot be baked into the C core: expected {expected!r}, "
                                 f"got {got!r} (controller/mpc/export/core.toml has the core's settings)")
    n = len(settings.estimator.measurements)
    if n > MAX_MEASUREMENTS:
        raise ParameterError(f"The 'estimator.measurements' setting names {n} outputs; the C core takes at most "
                             f"{MAX_MEASUREMENTS}")


def core_settings_file() -> Path:
    """The settings file of the core (``core.toml`` beside this module): the shipped settings with what the
    core bakes (no polishing, ``max_iter`` sized to its time budget)."""
    return Path(str(resources.files("controller.mpc.export") / "core.toml"))


def core_file(name: str) -> Path:
    """A file of the core shipped with the package."""
    return Path(str(resources.files("controller.mpc.export") / "c" / name))


def write_sources(ctrl: MpcController, folder: Path) -> CoreSources:
    """Write the C core of ``ctrl`` (built, never solved) into ``folder``.

    Raises
    ------
    ParameterError
        For settings the core cannot bake (:func:`check_bakeable`), or a controller that has solved.
    """
    check_bakeable(ctrl.settings)
    if any(data.qp.last is not None for data in ctrl._phases.values()):
        raise ParameterError("the C core is generated from a controller whose QPs never ran (their solvers' "
                             "state is the core's start): build a new MpcController")
    folder.mkdir(parents=True, exist_ok=True)
    solvers = generate_solvers(ctrl, folder)
    state_doubles = max(s.bound_doubles for s in solvers)
    for s in solvers:
        (folder / OSQP_DIR / f"{s.prefix}state.c").write_text(state_source(s, state_doubles))
    nav_work = navigation_source(ctrl, folder)
    qps = [d.qp for d in ctrl._phases.values()]
    n_vars = max(qp.n_variables for qp in qps)
    n_rows = max(qp._Arows.shape[0] for qp in qps)
    (folder / "htauv_mpc_config.h").write_text(config_header(ctrl, nav_work, state_doubles, n_vars, n_rows))
    (folder / "htauv_mpc_data.c").write_text(data_source(ctrl, [len(s.regions) for s in solvers]))
    for name in CORE_FILES:
        shutil.copyfile(core_file(name), folder / name)
    osqp_src = sorted(str(p.relative_to(folder)) for p in (folder / OSQP_DIR / "src").glob("*.c"))
    states = [f"{OSQP_DIR}/{s.prefix}state.c" for s in solvers]
    return CoreSources(folder, ["htauv_mpc.c", "htauv_mpc_data.c"], [*osqp_src, *states, "htauv_mpc_nav.c"])


def _run(cmd: list[str], cwd: Path) -> None:
    proc = subprocess.run(cmd, check=False, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SolverError(f"compiling the C core failed ({' '.join(cmd[:3])} ...):\n{proc.stderr[-4000:]}")


def compile_library(src: CoreSources, output: Path, compiler: str | None = None) -> Path:
    """Compile a source tree into a shared library at ``output``.

    Raises
    ------
    CompilerNotFound
        If no C compiler is found (:func:`plant.c_compiler.find_compiler`).
    SolverError
        If compiling fails (the compiler's messages).
    """
    cc = find_compiler(compiler)
    include = [f"-I{d}" for d in src.include_dirs]
    with tempfile.TemporaryDirectory(prefix="htauv-core-obj-") as tmp:
        objs = Path(tmp)
        for flags, files in ((STRICT_CFLAGS, src.strict), (GENERATED_CFLAGS, src.generated)):
            for f in files:
                obj = objs / (f.replace("/", "_").removesuffix(".c") + ".o")
                _run([cc, *flags, *include, "-c", str(src.folder / f), "-o", str(obj)], src.folder)
        output.parent.mkdir(parents=True, exist_ok=True)
        partial = output.with_suffix(output.suffix + f".{os.getpid()}.tmp")
        _run([cc, "-shared", "-o", str(partial), *sorted(str(p) for p in objs.glob("*.o")), "-lm"], src.folder)
        partial.replace(output)
    return output


def source_digest(src: CoreSources) -> str:
    """A digest of every source file, OSQP's generation-date comments left out."""
    h = hashlib.sha256()
    for path in sorted(p for p in src.folder.rglob("*") if p.is_file()):
        text = path.read_bytes()
        lines = [ln for ln in text.splitlines() if not ln.lstrip().startswith(b"* This file was autogenerated")]
        h.update(str(path.relative_to(src.folder)).encode() + b"\0" + b"\n".join(lines))
    return h.hexdigest()[:20]


def cache_dir() -> Path:
    """Where built cores are kept: ``$HTAUV_CACHE`` or a per-user folder under the temporary directory."""
    root = os.environ.get("HTAUV_CACHE")
    base = Path(root) if root else Path(tempfile.gettempdir()) / f"htauv-cache-{os.getuid()}"
    return base / "mpc-core"


def core_library(ctrl: MpcController, compiler: str | None = None) -> Path:
    """The shared library of ``ctrl``'s C core, built unless an identical source tree was built before."""
    with tempfile.TemporaryDirectory(prefix="htauv-core-src-") as tmp:
        src = write_sources(ctrl, Path(tmp))
        library = cache_dir() / source_digest(src) / "libhtauv_mpc.so"
        if not library.exists():
            compile_library(src, library, compiler)
    return library
