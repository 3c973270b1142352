"""The variables of the controller FMU: names, types, value references, start values, and what is baked.

Everything comes from the exported core (:class:`fmu.controller.core.CoreDescription`): the measured
signals by the plant FMU's output names, the set points, the commands by the plant FMU's input names,
the filter's states and disturbances. Value references, one contiguous range per kind in this order,
which ``block.c`` relies on (``block_config.h``)::

    0                       time
    real inputs             the measurements (NY), then the set points ``setpoint.<name>`` (NSP)
    integer inputs          mode, reset
    real outputs            the commands (NU), solve_time, x_hat.<state> (NX), d_hat.<name> (ND),
                            nav.depth, nav.depth_rate, nav.distance, qp.<command> (NU), elevator_low,
                            elevator_high, slack_pitch, slack_depth, x_pred.<state> (NX)
    integer outputs         phase, qp_status, iterations, fallback, dropouts
    constants               baked.<setting>: what the export baked in (a master cannot set them)
"""

from __future__ import annotations

from dataclasses import dataclass

from fmu.controller.core import CoreDescription

KINDS = ("time", "real_in", "int_in", "real_out", "int_out", "const")
"""Kinds of variable, in the order of their value-reference ranges."""


@dataclass(frozen=True)
class BlockVariable:
    """One variable of the controller FMU.

    Attributes
    ----------
    name, unit, description : str
    vr : int
        Value reference.
    kind : str
        One of :data:`KINDS`.
    start : float or None
        Start value (inputs, constants); None for outputs (calculated).
    required : bool
        A measurement: the master must connect it (the FMU refuses to step without it).
    """

    name: str
    unit: str
    description: str
    vr: int
    kind: str
    start: float | None = None
    required: bool = False

    @property
    def is_real(self) -> bool:
        return self.kind in ("time", "real_in", "real_out", "const")

    @property
    def causality(self) -> str:
        return {"time": "independent", "real_in": "input", "int_in": "input", "real_out": "output",
                "int_out": "output", "const": "local"}[self.kind]

    @property
    def variability(self) -> str:
        return {"time": "continuous", "real_in": "continuous", "const": "constant"}.get(self.kind, "discrete")


@dataclass(frozen=True)
class BlockLayout:
    """The variables of the controller FMU in value-reference order."""

    model_identifier: str
    variables: tuple[BlockVariable, ...]

    def by_kind(self, kind: str) -> list[BlockVariable]:
        return [v for v in self.variables if v.kind == kind]

    def first(self, kind: str) -> int:
        """The first value reference of a kind (where the next kind starts when it is empty)."""
        end = 0
        for k in KINDS:
            vs = self.by_kind(k)
            if k == kind:
                return vs[0].vr if vs else end
            end += len(vs)
        raise KeyError(kind)

    def vr(self, name: str) -> int:
        for v in self.variables:
            if v.name == name:
                return v.vr
        raise KeyError(name)


def layout(core: CoreDescription, model_identifier: str) -> BlockLayout:
    """The controller FMU's variables for an exported core."""
    vs: list[BlockVariable] = [BlockVariable("time", "s", "simulation time", 0, "time")]

    def add(name: str, unit: str, description: str, kind: str, start: float | None = None,
            required: bool = False) -> None:
        vs.append(BlockVariable(name, unit, description, len(vs), kind, start, required))

    for name in core.measurement_names:
        add(name, core.units.get(name, ""), f"measured {name} (the plant's output; NaN: a dropout)", "real_in", 0.0,
            True)
    for name, value in zip(core.setpoint_names, core.setpoint_start):
        add(f"setpoint.{name}", core.setpoint_units.get(name, ""), core.setpoint_descriptions.get(name, name),
            "real_in", value)
    modes = ", ".join(f"{v} {k}" for k, v in core.modes.items())
    add("mode", "", f"the mode: {modes}", "int_in", float(core.start_mode))
    add("reset", "", "1: restart the controller (phase logic, filter, plan) at this step; 0: run", "int_in", 0.0)
    for name in core.input_names:
        add(name, core.units.get(name, ""), f"command {name} (the plant's input)", "real_out")
    add("solve_time", "s", "wall time of the step's QP update and solve", "real_out")
    for name in core.state_names:
        add(f"x_hat.{name}", core.units.get(name, ""), f"filtered state {name}", "real_out")
    for name in core.disturbance_names:
        add(f"d_hat.{name}", core.units.get(name, ""), f"disturbance estimate {name}", "real_out")
    add("nav.depth", "m", "the phase logic's depth (positive down)", "real_out")
    add("nav.depth_rate", "m/s", "the phase logic's depth rate", "real_out")
    add("nav.distance", "m", "horizontal distance dead-reckoned through the water since the reset", "real_out")
    for name in core.input_names:
        add(f"qp.{name}", core.units.get(name, ""), f"the QP's first {name} before the projection", "real_out")
    elevator = core.units.get(core.input_names[0], "")
    add("elevator_low", elevator, "the phase's lower elevator bound", "real_out")
    add("elevator_high", elevator, "the phase's upper elevator bound", "real_out")
    add("slack_pitch", "rad", "the largest pitch-envelope slack of the QP", "real_out")
    add("slack_depth", "m", "the largest depth-envelope slack of the QP", "real_out")
    for name in core.state_names:
        add(f"x_pred.{name}", core.units.get(name, ""), f"the one-step prediction of {name} the QP starts from",
            "real_out")
    add("phase", "", f"the phase flown ({modes})", "int_out")
    add("qp_status", "", "the QP's status (0: solved, the only one applied)", "int_out")
    add("iterations", "", "the solver's iterations", "int_out")
    add("fallback", "", "fallback in use: 0 none (the QP), 1 the previous plan shifted, 2 the clipped LQR law",
        "int_out")
    add("dropouts", "", "measurements missing at this step", "int_out")
    for name, value, description in core.baked:
        add(f"baked.{name}", "", f"baked at export: {description}", "const", value)
    return BlockLayout(model_identifier, tuple(vs))
