"""Running an SSP archive of :mod:`fmu.ssp` in the standard masters: ``ecos simulate`` and libcosim.

Neither master runs Python in the loop: :func:`run_ecos` starts the ``ecos`` program of the ``ecospy``
wheel on the archive and reads back the CSV it writes; :func:`run_libcosim` loads the archive in
libcosim (``libcosimpy``) and steps it to the stop time, reading the requested variables after every
step. Both are fixed-step Jacobi masters: every FMU steps from the values its inputs had at the start of
the communication step, so a command reaches the plant one communication step after the measurement it
answers.

Start values: ecos applies every value of the archive's parameter set (:data:`fmu.ssp.PARAMETER_SET`),
states included; libcosim applies those of inputs and parameters only (it skips, with a warning, a state
that is an output), so a loop started anywhere but at the plant FMU's own start state gives libcosim the
states through :func:`run_libcosim`'s ``start``.
"""

from __future__ import annotations

import math
import os
import shutil
import stat
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from fmu.errors import FMUError
from fmu.ssp import PARAMETER_SET

ECOS_CSV_DECIMALS = 6
"""Decimals of the values in the CSV of ``ecos simulate`` (fixed-point: a value is within 5e-7 of the master's)."""


def ecos_executable(folder: str | Path | None = None) -> Path:
    """The ``ecos`` command-line program of the installed ``ecospy`` package, ready to run.

    The wheel ships the program inside the package without its executable bit; when it lacks one, a copy
    with the bit set is made in ``folder`` (default a new temporary folder) and returned.

    Raises
    ------
    FMUError
        If ``ecospy`` is not installed or ships no program for this platform.
    """
    try:
        import ecospy
    except ImportError:
        raise FMUError("the 'ecos' master needs the ecospy package (pip install ecospy)") from None
    program = Path(ecospy.__file__).parent / "binaries" / ("ecos.exe" if os.name == "nt" else "ecos")
    if not program.is_file():
        raise FMUError(f"ecospy ships no 'ecos' program for this platform (expected {program})")
    if os.access(program, os.X_OK):
        return program
    target = Path(folder) if folder is not None else Path(tempfile.mkdtemp(prefix="htauv_ecos_"))
    copy = target / program.name
    shutil.copyfile(program, copy)
    copy.chmod(copy.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return copy


def ecos_command(ssp: str | Path, *, step_size: float, stop_time: float, program: str | Path = "ecos") -> list[str]:
    """The ``ecos simulate`` command line that runs an archive of :func:`fmu.ssp.write_ssp` with its start
    values, single-threaded (the loop's two FMUs are too small to gain from threads)."""
    return [str(program), "simulate", "--path", str(ssp), "--stepSize", repr(float(step_size)),
            "--stopTime", repr(float(stop_time)), "--parameterSet", PARAMETER_SET, "--noParallel", "--logLevel",
            "warn"]


def read_ecos_csv(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of an ``ecos simulate`` CSV: ``{"time": (n,), "<component>.<variable>": (n,), ...}``.

    ecos names a column ``<component>::<variable>[REAL]``; the type suffix is dropped and ``::`` becomes ``.``.
    """
    lines = Path(path).read_text().splitlines()
    if len(lines) < 2:
        raise FMUError(f"the ecos CSV '{path}' holds no rows")
    header = [h.strip() for h in lines[0].split(",")]
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:] if line.strip()])
    out = {}
    for i, name in enumerate(header):
        key = name.split("[")[0].replace("::", ".") if "::" in name else name
        out[key] = data[:, i]
    return out


def run_ecos(ssp: str | Path, *, step_size: float, stop_time: float, folder: str | Path | None = None,
             timeout: float = 600.0) -> tuple[dict[str, np.ndarray], float]:
    """Run an SSP archive with ``ecos simulate``; returns its CSV's columns (:func:`read_ecos_csv`) and the
    program's wall time (s).

    The CSV carries :data:`ECOS_CSV_DECIMALS` decimals. ``folder`` receives a copy of the archive and the
    CSV (default a temporary folder, removed afterwards).

    Raises
    ------
    FMUError
        If the program fails (the message carries its last output lines) or writes no CSV.
    """
    import time

    with tempfile.TemporaryDirectory(prefix="htauv_ecos_") as tmp:
        work = Path(folder) if folder is not None else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        archive = work / Path(ssp).name
        if archive.resolve() != Path(ssp).resolve():
            shutil.copyfile(ssp, archive)
        program = ecos_executable(tmp)
        cmd = ecos_command(archive.name, step_size=step_size, stop_time=stop_time, program=program)
        start = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            raise FMUError(f"ecos simulate did not finish within {timeout:g} s") from None
        wall = time.perf_counter() - start
        csv = work / (archive.stem + ".csv")
        if proc.returncode != 0 or not csv.is_file():
            tail = " | ".join((proc.stdout + proc.stderr).strip().splitlines()[-5:])
            raise FMUError(f"ecos simulate failed (exit {proc.returncode}): {tail or 'no output'}")
        return read_ecos_csv(csv), wall


def run_libcosim(ssp: str | Path, variables: Mapping[str, Sequence[str]], *, step_size: float, stop_time: float,
                 start: Mapping[str, Mapping[str, float]] | None = None) -> dict[str, np.ndarray]:
    """Run an SSP archive in libcosim; returns ``{"time": (n,), "<component>.<variable>": (n,)}`` after each step.

    Parameters
    ----------
    ssp : str or Path
    variables : mapping of str to sequence of str
        The real variables to record, by component.
    step_size, stop_time : float
        The fixed communication step and the end (s); the run starts at 0.
    start : mapping, optional
        ``{component: {variable: value}}`` initial values set besides the archive's parameter set (the states
        libcosim does not take from it).

    Raises
    ------
    FMUError
        If libcosim cannot load the archive, a component or variable is unknown, or a step fails.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    try:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(step_size * 1e9))
    except AssertionError as exc:
        raise FMUError(f"libcosim cannot load '{ssp}': {exc}") from None
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {}
    refs: dict[str, dict[str, int]] = {}
    for info in execution.slave_infos():
        name = info.name.decode()
        index[name] = info.index
        refs[name] = {v.name.decode(): v.reference for v in execution.slave_variables(info.index)}
    wanted = [(c, list(v)) for c, v in variables.items()] + [(c, list(v)) for c, v in (start or {}).items()]
    for comp, names in wanted:
        if comp not in refs:
            raise FMUError(f"the archive has no component '{comp}'; it has: {', '.join(refs)}")
        unknown = [n for n in names if n not in refs[comp]]
        if unknown:
            raise FMUError(f"the component '{comp}' has no variable '{unknown[0]}'")
    for comp, values in (start or {}).items():
        for name, value in values.items():
            execution.real_initial_value(index[comp], refs[comp][name], float(value))
    n = math.floor(stop_time / step_size + 1e-9)
    rows: dict[str, list[float]] = {"time": []}
    columns = [(comp, name) for comp, names in variables.items() for name in names]
    for comp, name in columns:
        rows[f"{comp}.{name}"] = []
    for k in range(n):
        if not execution.step(1):
            raise FMUError(f"libcosim failed in the step from t = {k * step_size:g} s")
        rows["time"].append((k + 1) * step_size)
        for comp, group in variables.items():
            values = observer.last_real_values(index[comp], [refs[comp][v] for v in group])
            for name, value in zip(group, values):
                rows[f"{comp}.{name}"].append(float(value))
    return {k: np.array(v) for k, v in rows.items()}
