"""A mission plan's legs for a loop with no Python: the mode and set points as time tables, in a small FMU.

A plan's legs end on the vehicle's state (a depth reached, a distance run), judged by the Python mission
logic. :func:`record_schedule` flies the plan once with the Python controller and records, step by step,
the mode and set points of the phase it flew; :func:`build_schedule_fmu` bakes that table into a
Co-Simulation FMU (the block layer of the controller FMU, no inputs) whose outputs are the mode and the
set points as step functions of time, connected name to name to the controller FMU's inputs.

The loop then replays the Python run's leg sequence exactly: the no-Python loop flies the legs at the
times the Python loop flew them. It does not judge a leg's end on its own state; a plan FMU with the
completion rules in C would, at the price of a second copy of the leg logic and its parity test.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmu.build import binary_dir, copy_fmi_common, find_compiler, fmi_header_dir
from fmu.codegen import _c_double
from fmu.controller.build import FMI_HEADERS, FMI_LAYER, LAYER_CFLAGS, _compile, _suffix, block_source_dir
from fmu.controller.core import MODES, SETPOINT_DESCRIPTIONS, SETPOINT_UNITS, mission_setpoints
from fmu.controller.description import block_config, build_description, model_description
from fmu.controller.layout import BlockLayout, BlockVariable
from plant.errors import ParameterError
from plant.files import atomic_file, check_writable_folder

MODEL_IDENTIFIER = "htauv_schedule"


@dataclass(frozen=True)
class Schedule:
    """Mode and set points as step functions of time.

    Attributes
    ----------
    times : tuple of float
        Start of each row (s), increasing from 0.
    modes : tuple of int
        The controller's mode of each row (``HTAUV_MPC_MODE_*``).
    setpoints : tuple of tuple of float
        The set points of each row, over ``setpoint_names``.
    setpoint_names : tuple of str
    sample_time : float
        s: the schedule steps with the controller.
    """

    times: tuple[float, ...]
    modes: tuple[int, ...]
    setpoints: tuple[tuple[float, ...], ...]
    setpoint_names: tuple[str, ...]
    sample_time: float

    def at(self, t: float) -> tuple[int, tuple[float, ...]]:
        """The mode and set points in force at ``t``."""
        row = 0
        while row + 1 < len(self.times) and self.times[row + 1] <= t + 1e-6 * self.sample_time:
            row += 1
        return self.modes[row], self.setpoints[row]


class _Recorder:
    """A controller that records, after each step, the phase its mission flew (delegates the rest)."""

    def __init__(self, ctrl: Any) -> None:
        self._ctrl = ctrl
        self.rows: list[tuple[float, int, tuple[float, ...]]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ctrl, name)

    def step(self, t: float, y: Any) -> Any:
        u = self._ctrl.step(t, y)
        spec = self._ctrl.mission.spec
        self.rows.append((float(t), int(spec.phase), mission_setpoints(spec)))
        return u


def record_schedule(ctrl: Any, **run: Any) -> tuple[Schedule, Any]:
    """Fly ``ctrl`` (a Python mission controller) with :func:`~controller.missions.closed_loop.run_mission`
    and record the mode and set points of each step: the schedule and the run.

    ``run`` goes to ``run_mission`` (``plant``, ``noise``, ...).
    """
    from controller.missions.closed_loop import run_mission
    from controller.mpc.export.tables import SETPOINT_NAMES

    recorder = _Recorder(ctrl)
    result = run_mission(recorder, **run)
    times: list[float] = []
    modes: list[int] = []
    setpoints: list[tuple[float, ...]] = []
    for t, mode, sp in recorder.rows:
        if not modes or (mode, sp) != (modes[-1], setpoints[-1]):
            times.append(t)
            modes.append(mode)
            setpoints.append(sp)
    return Schedule(tuple(times), tuple(modes), tuple(setpoints), SETPOINT_NAMES, float(ctrl.sample_time)), result


def layout(schedule: Schedule) -> BlockLayout:
    """The schedule FMU's variables: the set points (``setpoint.<name>``), then the mode."""
    vs = [BlockVariable("time", "s", "simulation time", 0, "time")]
    for name, unit, text in zip(schedule.setpoint_names, SETPOINT_UNITS, SETPOINT_DESCRIPTIONS):
        vs.append(BlockVariable(f"setpoint.{name}", unit, text, len(vs), "real_out"))
    modes = ", ".join(f"{v} {k}" for k, v in MODES.items())
    vs.append(BlockVariable("mode", "", f"the mode: {modes}", len(vs), "int_out"))
    return BlockLayout(MODEL_IDENTIFIER, tuple(vs))


def _table(schedule: Schedule) -> str:
    def array(ctype: str, name: str, values: Sequence[str]) -> str:
        return f"static const {ctype} {name}[{len(values)}] = {{{', '.join(values)}}};\n"

    text = "/* Generated by fmu.controller.schedule: do not edit. */\n"
    text += f"#define SCHEDULE_ROWS {len(schedule.times)}\n#define SCHEDULE_NSP {len(schedule.setpoint_names)}\n"
    text += array("double", "SCHEDULE_TIME", [_c_double(t) for t in schedule.times])
    text += array("int", "SCHEDULE_MODE", [str(m) for m in schedule.modes])
    text += array("double", "SCHEDULE_SETPOINTS", [_c_double(v) for row in schedule.setpoints for v in row])
    return text


def build_schedule_fmu(schedule: Schedule, path: str | Path, *, fmi_version: int = 2,
                       compiler: str | None = None) -> Path:
    """Compile and package the schedule's Co-Simulation FMU (FMI 2.0 or 3.0).

    Raises
    ------
    ParameterError
        For a bad file name, FMI version or an empty schedule.
    FMUError
        If no compiler is found or compilation fails.
    """
    if fmi_version not in FMI_LAYER:
        raise ParameterError(f"The 'fmi_version' must be 2 or 3. Got {fmi_version!r} instead.")
    if not schedule.times:
        raise ParameterError("the schedule has no rows; record it from a run of at least one step")
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError(f"The output file must end in '.fmu'. Got {str(path)!r} instead.")
    check_writable_folder(path.parent, "the FMU's folder")
    cc = find_compiler(compiler)
    lay = layout(schedule)
    digest = hashlib.sha256(repr((fmi_version, schedule)).encode()).digest()
    token = "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"
    with tempfile.TemporaryDirectory(prefix="htauv_schedule_fmu_") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for name in ("block.h", "block.c", "block_model.h", "schedule_block.c", FMI_LAYER[fmi_version]):
            shutil.copyfile(block_source_dir() / name, src / name)
        shutil.copyfile(block_source_dir() / "schedule_block_data.h", src / "block_data.h")
        common = copy_fmi_common(src, fmi_version)
        for name in FMI_HEADERS[fmi_version]:
            shutil.copyfile(fmi_header_dir() / name, src / name)
        header, body = block_config(lay, token, sample_time=schedule.sample_time)
        (src / "block_config.h").write_text(header)
        (src / "block_config.c").write_text(body)
        (src / "schedule_table.h").write_text(_table(schedule))
        sources = ["block_config.c", "block.c", "schedule_block.c", *common, FMI_LAYER[fmi_version]]
        library = root / "binaries" / binary_dir(fmi_version) / (MODEL_IDENTIFIER + _suffix())
        _compile(cc, src, ((LAYER_CFLAGS, sources),), (), library)
        (src / "buildDescription.xml").write_bytes(build_description(lay, sources, ()))
        rows = len(schedule.times)
        text = (f"Mode and set-point schedule of {rows} rows (step functions of time, recorded from a Python run of "
                f"a mission plan), sampled every {schedule.sample_time:g} s")
        stop = schedule.times[-1] + schedule.sample_time
        (root / "modelDescription.xml").write_bytes(
            model_description(lay, fmi_version=fmi_version, token=token, sources=sources, stop_time=stop,
                              sample_time=schedule.sample_time, description=text))
        with atomic_file(path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    zf.write(file, file.relative_to(root).as_posix())
    return path
