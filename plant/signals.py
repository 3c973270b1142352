"""Signal and actuator tables of the vehicles: names, units and descriptions, written once.

Every name and unit the toolkit shows -- CSV columns, plot axes, python-control signal names,
FMU variables, settings keys -- comes from these tables through :class:`plant.model.GliderModel`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Signal:
    """A named model signal (state, input, output or parameter)."""

    name: str
    unit: str
    description: str


POSITION, RATE = "position", "rate"
"""Kinds of :class:`Actuator`: a position command the state follows (servo), or the state's rate."""


@dataclass(frozen=True)
class Actuator:
    """One input of the model and the actuator state it drives, with their limits (SI units).

    Attributes
    ----------
    input : str
        Input name (e.g. ``delta_cmd``).
    state : str
        The state the input drives (e.g. ``delta``).
    kind : {"position", "rate"}
        ``"position"``: the state follows the command (a servo); ``"rate"``: the input is the
        state's rate (a piston, pump or sliding-mass drive, faded out at the travel ends).
    low, high : float
        Limits of the input.
    travel : tuple of float
        ``(low, high)`` limits of the state.
    rate_limit : float or None
        Largest rate of the state (position kind: the servo's rate limit), per second.
    """

    input: str
    state: str
    kind: str
    low: float
    high: float
    travel: tuple[float, float]
    rate_limit: float | None = None


_KINEMATIC_STATES = (
    Signal("x", "m", "horizontal position (earth frame)"),
    Signal("z", "m", "depth, positive down"),
    Signal("theta", "rad", "pitch angle, positive nose-up"),
    Signal("v1", "m/s", "surge velocity (body x)"),
    Signal("v3", "m/s", "heave velocity (body z, down)"),
    Signal("q", "rad/s", "pitch rate"),
)
_COMMON_OUTPUTS = (
    Signal("x", "m", "horizontal position"),
    Signal("z", "m", "depth, positive down"),
    Signal("theta", "rad", "pitch angle"),
    Signal("q", "rad/s", "pitch rate"),
    Signal("alpha", "rad", "angle of attack"),
    Signal("zeta", "rad", "glide angle theta - alpha (negative diving)"),
    Signal("V", "m/s", "glide speed"),
    Signal("z_dot", "m/s", "depth rate, positive down"),
    Signal("m_0", "kg", "net buoyancy (positive heavy)"),
)

HTAUV_STATES = _KINEMATIC_STATES + (
    Signal("d_p", "m", "piston displacement (positive takes in water)"),
    Signal("delta", "rad", "elevator angle, positive trailing edge down"),
)
HTAUV_INPUTS = (
    Signal("delta_cmd", "rad", "elevator angle command"),
    Signal("piston_speed_cmd", "m/s", "piston speed command"),
)
HTAUV_OUTPUTS = _COMMON_OUTPUTS + (HTAUV_STATES[6], HTAUV_STATES[7])

SLOCUM_STATES = _KINEMATIC_STATES + (
    Signal("r_p1", "m", "sliding-mass x position"),
    Signal("m_b", "kg", "ballast mass"),
)
SLOCUM_INPUTS = (
    Signal("slider_speed_cmd", "m/s", "sliding-mass speed command"),
    Signal("ballast_rate_cmd", "kg/s", "ballast pump rate command"),
)
SLOCUM_OUTPUTS = _COMMON_OUTPUTS + (SLOCUM_STATES[6], SLOCUM_STATES[7])


THRUST_STATE = Signal("thrust", "N", "thrust of both thrusters along body x")
THRUST_INPUT = Signal("thrust_cmd", "N", "thrust command")

ENERGY_STATES = (
    Signal("E_propulsion", "J", "electric energy spent by the thrusters"),
    Signal("E_buoyancy", "J", "electric energy spent pumping ballast water out"),
    Signal("E_hotel", "J", "electric energy spent by the hotel load"),
)
"""Accumulators of the energy spent: they integrate the power outputs and feed nothing back."""
POWER_OUTPUTS = (
    Signal("P_propulsion", "W", "electric power of the thrusters"),
    Signal("P_buoyancy", "W", "electric power of the buoyancy engine"),
    Signal("P_hotel", "W", "hotel load"),
)
ENERGY_TOTAL = Signal("E_total", "J", "electric energy spent in all")

PATH_STATES = ("x", "z") + tuple(s.name for s in ENERGY_STATES)
"""States that move at a steady glide but do not enter the dynamics: the position and the energy
accumulators (a linear model's values of them are deviations from the nominal path)."""


def vehicle_signals(core: tuple[tuple[Signal, ...], tuple[Signal, ...], tuple[Signal, ...]],
                    thruster: bool) -> tuple[tuple[Signal, ...], tuple[Signal, ...], tuple[Signal, ...]]:
    """``(states, inputs, outputs)`` of a vehicle: its glider ``core`` (``(states, inputs, outputs)`` without
    thrusters and energy, :attr:`plant.params.vehicles.Vehicle.signals`), then with a thruster its state
    ``thrust`` and input ``thrust_cmd``, then the energy accumulators; the outputs add the thrust, the
    powers and the energies."""
    states, inputs, outputs = core
    propulsion = (THRUST_STATE,) if thruster else ()
    powers = POWER_OUTPUTS if thruster else POWER_OUTPUTS[1:]
    energies = ENERGY_STATES if thruster else ENERGY_STATES[1:]
    return (states + propulsion + energies, inputs + ((THRUST_INPUT,) if thruster else ()),
            outputs + propulsion + powers + energies + (ENERGY_TOTAL,))


class SignalNames:
    """Name look-ups for a class with ``states``, ``inputs`` and ``outputs`` tuples of :class:`Signal`."""

    states: tuple[Signal, ...]
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.outputs)


def name_index(names: tuple[str, ...], name: str, what: str) -> int:
    """Position of ``name`` in ``names``; ``KeyError`` listing them if unknown (``what``: their kind)."""
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"unknown {what} '{name}'; expected one of: {', '.join(names)}") from None



class ModelNames(SignalNames):
    """Sizes and name look-ups of a model with ``states``, ``inputs``, ``outputs`` and ``parameters``."""

    parameters: tuple[Signal, ...]

    @property
    def nx(self) -> int:
        return len(self.states)

    @property
    def nu(self) -> int:
        return len(self.inputs)

    @property
    def ny(self) -> int:
        return len(self.outputs)

    @property
    def n_params(self) -> int:
        """Number of entries of the parameter vector ``p``."""
        return len(self.parameters)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.parameters)

    @property
    def steady_states(self) -> tuple[str, ...]:
        """The states constant at a steady glide: all but :data:`PATH_STATES` (position and energies)."""
        return tuple(n for n in self.state_names if n not in PATH_STATES)

    def state_index(self, name: str) -> int:
        """Index of a state by name; ``KeyError`` listing the names if unknown."""
        return name_index(self.state_names, name, "state")

    def input_index(self, name: str) -> int:
        return name_index(self.input_names, name, "input")

    def output_index(self, name: str) -> int:
        return name_index(self.output_names, name, "output")

    def parameter_index(self, name: str) -> int:
        return name_index(self.parameter_names, name, "parameter")

    def signal(self, name: str) -> Signal:
        """The state, input or output of that name (outputs first); ``KeyError`` listing the names."""
        for group in (self.outputs, self.states, self.inputs):
            for sig in group:
                if sig.name == name:
                    return sig
        names = dict.fromkeys(self.output_names + self.state_names + self.input_names)
        raise KeyError(f"unknown signal '{name}'; expected one of: {', '.join(names)}")
