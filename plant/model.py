"""The vertical-plane glide model in CasADi: the single source of truth.

Frames and signs (as in the source paper): body frame with its origin at the
centre of buoyancy (CB), x forward, z down; pitch ``theta`` positive nose-up;
angle of attack ``alpha = atan2(v3, v1)``; glide angle ``zeta = theta - alpha``
(negative while diving); elevator ``delta`` positive trailing edge down.

Derivation
----------
The system is the rigid hull (static mass ``m_s`` with its CG at ``r_s``,
pitch inertia ``J2`` about the CB including added inertia), the ballast water
``m_b`` at the CB, the added mass of the fluid ``M_f = diag(m_f1, m_f3)`` and
one internal moving mass ``m_p`` at ``r_p = (r_p1, r_p3)`` whose motion along x
is prescribed by its actuator. With ``v = (v1, v3)`` and ``omega = q`` the
kinetic energy of hull, fluid and moving mass is (seed eqs 23-26)::

    T = 1/2 (m_s + m_b) |v|^2 + m_s v . (omega x r_s) + 1/2 J2 q^2
      + 1/2 (m_f1 v1^2 + m_f3 v3^2) + 1/2 m_p |v + omega x r_p + r_p_dot|^2

The body-frame momenta are its gradients, ``P = dT/dv`` and ``Pi = dT/domega``
(eqs 28-30), and they obey Kirchhoff's equations (eqs 19-20)::

    P_dot  = P x omega + F,        F = m_0 g R^T k + F_hydro
    Pi_dot = Pi x omega + P x v + tau,
    tau    = r_s x m_s g R^T k + r_p x m_p g R^T k + M_hydro

with the net buoyancy ``m_0 = m_s + m_p + m_b - m`` (``m``: displaced mass).
``P`` and ``Pi`` are affine in ``(v1, v3, q)``; differentiating them along the
prescribed motion of ``r_p1`` and ``m_b`` and solving for the accelerations
gives the state equations. The model builds exactly this with CasADi (``T`` is
written once, its gradients and their time derivatives are taken
symbolically), so no hand-expanded copy of the equations exists.

Written out for ``r_s = (r_s1, r_s3)``, ``P_p = m_p (v1 + q r_p3 + r_p1_dot,
v3 - q r_p1)`` and ``m_1 = m_s + m_b + m_f1``, ``m_3 = m_s + m_b + m_f3``::

    P1  = m_1 v1 + m_s q r_s3 + P_p1
    P3  = m_3 v3 - m_s q r_s1 + P_p3
    Pi2 = J2 q + m_s (r_s3 v1 - r_s1 v3) + r_p3 P_p1 - r_p1 P_p3
    P1_dot  = -P3 q - m_0 g sin(theta) + L sin(alpha) - D cos(alpha)
    P3_dot  =  P1 q + m_0 g cos(theta) - L cos(alpha) - D sin(alpha)
    Pi2_dot = P3 v1 - P1 v3 - m_s g (r_s1 cos(theta) + r_s3 sin(theta))
              - m_p g (r_p1 cos(theta) + r_p3 sin(theta)) + M_DL

Where this differs from the printed vertical-plane equations (42-53)
--------------------------------------------------------------------
The printed equations follow the Leonard-Graver form, in which ``m_1, m_3,
J2`` exclude the moving mass, the moving mass's momentum ``P_p`` is a state
and the internal force ``u_p = dP_p/dt`` an input. Here the moving mass enters
through ``T`` and follows its actuator exactly, so ``u_p`` never appears (its
effect is part of ``dP/dt``); the two forms are equivalent where the printed
one is right. The places where it is not, or needs a reading:

1. Eq 46: the Coriolis term is ``+m_1 v1 q`` (from ``((M v + P_p) x omega)_3 =
   (m_1 v1 + P_p1) q``), not ``-m_1 v1 q``; with the printed sign the added-mass
   coupling does work and energy is not conserved.
2. Eq 40's ``omega x r_p x P_p`` must be read ``(omega x r_p) x P_p``; its planar
   form is eq 47's ``-(r_p1 P_p1 + r_p3 P_p3) q``, which is right. Read as
   ``omega x (r_p x P_p)`` it vanishes in the plane (both factors lie along y)
   and energy is not conserved. (In the total-momentum form used here the term
   is part of ``P3 v1 - P1 v3``.)
3. The static-mass CG offset ``r_s`` enters eq 47 only through the gravity
   moment. It also couples surge, heave and pitch inertially (the off-diagonal
   blocks ``m_s r_s^`` of eq 23, dropped in eqs 31-32): the ``m_s q r_s3`` and
   ``m_s q r_s1`` terms of ``P1, P3`` and the ``m_s (r_s3 v1 - r_s1 v3)`` term of
   ``Pi2``. Without them a CG offset pumps energy into the pitch oscillation.
4. Eq 47's gravity moment ``-m g (r_rx cos(theta) + r_rz sin(theta))`` is right
   only with ``m r_r`` the first moment of all the masses, the piston at its
   current position included (``m_s r_s + m_p r_p``; the ballast water, at the
   CB like the buoyancy, adds none); with eq 40's separate ``m_p g r_p^ R^T k``
   term the piston would count twice. Here static and moving mass each
   contribute at their own position.
5. Eq 57 writes the elevator drag as ``K_Ddelta * delta * V^2``; drag cannot
   change sign with the deflection, so it is ``K_Ddelta * |delta| * V^2``.
6. A pitch-damping moment ``Kq q V^2`` is added to eq 58 (the CFD tables are
   steady and cannot show it; without it the pitch mode is barely damped).
7. Eqs 42-45 and 48-53 are right as printed (eq 43: ``z_dot = -v1 sin(theta) +
   v3 cos(theta)``, z down).

Actuators
---------
Elevator: the command is clipped to the angle limit and followed by a
first-order servo whose rate is clipped to the rate limit. Piston (HTAUV),
sliding mass and ballast pump (Slocum): the input is a speed command, clipped to
the speed limit and faded out over the last ``END_STOP_TIME_CONSTANT`` seconds
of travel before a stroke end (``min(v, (hi - s)/tau)``), so the position
approaches but never passes its limits. The moving mass's acceleration needed
in ``dP/dt`` is the derivative of that gated speed along the motion (exact for
commands held constant between samples, as a zero-order hold gives).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from plant.errors import ParameterError
from plant.hydro import body_force, force_coefficients
from plant.params import ROLE_COEFFICIENT, HtauvParams, ParameterSpec, Params, SlocumParams, parameter_specs
from plant.signals import (
    HTAUV_INPUTS,
    HTAUV_OUTPUTS,
    HTAUV_STATES,
    POSITION,
    RATE,
    SLOCUM_INPUTS,
    SLOCUM_OUTPUTS,
    SLOCUM_STATES,
    VEHICLE_SIGNALS,
    Actuator,
    Signal,
    SignalNames,
    known_signals,
    name_index,
)

__all__ = [
    "END_STOP_TIME_CONSTANT", "HTAUV_INPUTS", "HTAUV_OUTPUTS", "HTAUV_STATES", "POSITION", "RATE",
    "SLOCUM_INPUTS", "SLOCUM_OUTPUTS", "SLOCUM_STATES", "VEHICLE_SIGNALS", "Actuator", "GliderModel", "Signal",
    "SignalNames", "known_signals",
]

END_STOP_TIME_CONSTANT = 1.0
"""Time (s) over which a speed command fades out before a stroke end."""


def _gated_speed(cmd: ca.SX, pos: ca.SX, lo: ca.SX, hi: ca.SX, vmax: ca.SX) -> ca.SX:
    """Speed command clipped to ``vmax`` and faded out before the stroke ends ``lo``/``hi``."""
    v = ca.fmin(ca.fmax(cmd, -vmax), vmax)
    return ca.fmax(ca.fmin(v, (hi - pos) / END_STOP_TIME_CONSTANT), (lo - pos) / END_STOP_TIME_CONSTANT)


class GliderModel(SignalNames):
    """The nonlinear vertical-plane glide model of one parameter set.

    Parameters
    ----------
    params : HtauvParams or SlocumParams
        The parameter set. Its numeric values become the default of the
        symbolic parameter vector ``p`` (``self.p0``).
    hydrodynamics : bool, default True
        With ``False`` lift, drag, hydrodynamic moment and pitch damping are
        dropped (used to check energy conservation).

    Attributes
    ----------
    f : casadi.Function
        ``xdot = f(x, u, p)``, shapes (nx,), (nu,), (n_params,) -> (nx,).
    h : casadi.Function
        ``y = h(x, u, p)`` -> (ny,).
    energy : casadi.Function
        ``E = energy(x, u, p)``: kinetic energy of hull, added mass and moving
        mass plus the potential energy of gravity and buoyancy (J).
    states, inputs, outputs, parameters : tuple of Signal
        Ordered names, units and descriptions.
    parameter_specs : tuple of ParameterSpec
        The parameters with their metadata (range, role, tunability), in the order of ``p``.
    p0 : numpy.ndarray
        Parameter values of ``params``, shape (n_params,).
    """

    def __init__(self, params: Params, *, hydrodynamics: bool = True) -> None:
        if not isinstance(params, (HtauvParams, SlocumParams)):
            raise ParameterError(f"params must be HtauvParams or SlocumParams, got {type(params).__name__}")
        self.params = params
        self.hydrodynamics = bool(hydrodynamics)
        self.kind = params.kind
        self.parameter_specs: tuple[ParameterSpec, ...] = parameter_specs(params)
        self.parameters = tuple(Signal(s.name, s.unit, s.description) for s in self.parameter_specs)
        self.p0 = np.array([s.value for s in self.parameter_specs], dtype=float)
        self.states, self.inputs, self.outputs = VEHICLE_SIGNALS[self.kind]
        self._build()

    # ----------------------------------------------------------------- names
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

    def hydro_coefficients(self, p: np.ndarray | None = None) -> dict[str, float]:
        """The hydrodynamic coefficients by key (``"KL"``, ``"KD_delta"``, ...) from ``p`` (default ``p0``).

        The coefficients are the parameters whose metadata role is
        :data:`~plant.params.ROLE_COEFFICIENT`; :func:`plant.hydro.force_coefficients` takes this mapping.
        """
        pv = self.p0 if p is None else p
        return {s.key: float(pv[i]) for i, s in enumerate(self.parameter_specs) if s.role == ROLE_COEFFICIENT}

    # ----------------------------------------------------------- actuators
    @property
    def actuators(self) -> tuple[Actuator, ...]:
        """The actuators in input order: each input, the state it drives and their limits."""
        p = self.params
        if isinstance(p, HtauvParams):
            e, pis = p.elevator, p.piston
            return (Actuator("delta_cmd", "delta", POSITION, -e.max_angle, e.max_angle,
                             (-e.max_angle, e.max_angle), e.max_rate),
                    Actuator("piston_speed_cmd", "d_p", RATE, -pis.max_speed, pis.max_speed,
                             (pis.stroke_min, pis.stroke_max)))
        s, b = p.sliding_mass, p.ballast
        return (Actuator("slider_speed_cmd", "r_p1", RATE, -s.max_speed, s.max_speed,
                         (s.position_min, s.position_max)),
                Actuator("ballast_rate_cmd", "m_b", RATE, -b.max_rate, b.max_rate, (b.mass_min, b.mass_max)))

    def actuator(self, name: str) -> Actuator:
        """The actuator of an input or actuator state by name; ``KeyError`` listing them if unknown."""
        for a in self.actuators:
            if name in (a.input, a.state):
                return a
        raise KeyError(f"unknown actuator '{name}'; expected one of: "
                       f"{', '.join(n for a in self.actuators for n in (a.input, a.state))}")

    @property
    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of the inputs, each shape (nu,)."""
        return (np.array([a.low for a in self.actuators]), np.array([a.high for a in self.actuators]))

    @property
    def actuator_state_bounds(self) -> dict[str, tuple[float, float]]:
        """Travel limits of the actuator states, by state name, in state order."""
        return {a.state: a.travel for a in sorted(self.actuators, key=lambda a: self.state_index(a.state))}

    @property
    def buoyancy_state(self) -> str:
        """The actuator state that sets the net buoyancy (``d_p`` of the htauv, ``m_b`` of the Slocum)."""
        return "d_p" if isinstance(self.params, HtauvParams) else "m_b"

    def net_buoyancy(self, actuator: float) -> float:
        """Net buoyancy m_0 (kg) at a piston displacement (HTAUV) or ballast mass (Slocum)."""
        p = self.params
        if isinstance(p, HtauvParams):
            return p.net_buoyancy_offset + p.piston_buoyancy_gain * actuator
        return p.net_buoyancy_offset + actuator

    # ---------------------------------------------------------------- build
    def _build(self) -> None:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", self.n_params)
        P = {name: p[i] for i, name in enumerate(self.parameter_names)}  # parameters by "section.key"

        _, z, theta, v1, v3, q = (x[i] for i in range(6))
        g = P["environment.g"]
        m_disp, m_s = P["body.displaced_mass"], P["body.static_mass"]
        r_s1, r_s3 = P["body.cg_x"], P["body.cg_z"]
        m_p, r_p3 = P["body.moving_mass"], P["body.moving_mass_z"]
        m_f1, m_f3, J2 = P["body.added_mass_x"], P["body.added_mass_z"], P["body.pitch_inertia"]

        # Internal coordinates: moving-mass position r_p1 and ballast m_b, their rates, and the
        # moving mass's acceleration along the actuator motion.
        if self.kind == "htauv":
            d_p, delta = x[6], x[7]
            gain = 2.0 * P["environment.rho"] * ca.pi * P["piston.radius"] ** 2
            speed = _gated_speed(u[1], d_p, P["piston.stroke_min"], P["piston.stroke_max"],
                                 P["piston.max_speed"])
            r_p1 = P["piston.rest_position_x"] + d_p
            r_p1_dot = speed
            m_b, m_b_dot = gain * d_p, gain * speed
            accel = ca.jacobian(speed, d_p) * speed
            delta_target = ca.fmin(ca.fmax(u[0], -P["elevator.max_angle"]), P["elevator.max_angle"])
            rate = P["elevator.max_rate"]
            delta_dot = ca.fmin(ca.fmax((delta_target - delta) / P["elevator.time_constant"], -rate), rate)
            actuator_rates = [speed, delta_dot]
        else:
            r_p1, m_b = x[6], x[7]
            r_p1_dot = _gated_speed(u[0], r_p1, P["sliding_mass.position_min"],
                                    P["sliding_mass.position_max"], P["sliding_mass.max_speed"])
            m_b_dot = _gated_speed(u[1], m_b, P["ballast.mass_min"], P["ballast.mass_max"],
                                   P["ballast.max_rate"])
            accel = ca.jacobian(r_p1_dot, r_p1) * r_p1_dot
            delta = ca.SX(0)
            actuator_rates = [r_p1_dot, m_b_dot]
        m_0 = m_s + m_p + m_b - m_disp

        # Kinetic energy as a function of the generalised velocities w and internal coordinates s.
        w = ca.SX.sym("w", 3)  # v1, v3, q
        s = ca.SX.sym("s", 3)  # r_p1, r_p1_dot, m_b
        V1, V3, Q = w[0], w[1], w[2]
        R1, R1d, MB = s[0], s[1], s[2]
        T = (0.5 * (m_s + MB) * (V1 ** 2 + V3 ** 2) + m_s * Q * (r_s3 * V1 - r_s1 * V3)
             + 0.5 * J2 * Q ** 2 + 0.5 * (m_f1 * V1 ** 2 + m_f3 * V3 ** 2)
             + 0.5 * m_p * ((V1 + Q * r_p3 + R1d) ** 2 + (V3 - Q * R1) ** 2))
        mom = ca.gradient(T, w)  # (P1, P3, Pi2)
        inertia = ca.jacobian(mom, w)
        dmom_ds = ca.jacobian(mom, s)

        # Hydrodynamics (seed eqs 54-58 plus pitch damping), as body-frame force and moment.
        speed_sq = v1 ** 2 + v3 ** 2
        V = ca.sqrt(speed_sq)  # output only; the forces use body_force
        alpha = ca.atan2(v3, v1)
        if self.hydrodynamics:
            k = {spec.key: P[spec.name] for spec in self.parameter_specs if spec.role == ROLE_COEFFICIENT}
            CL, CD, CM = force_coefficients(alpha, delta, q, k)
            F1_h, F3_h = body_force(v1, v3, CL, CD)
            M_h = CM * speed_sq
        else:
            F1_h = F3_h = M_h = ca.SX(0)

        sub_s = ca.vertcat(r_p1, r_p1_dot, m_b)
        sub_w = ca.vertcat(v1, v3, q)
        mom_x = ca.substitute(mom, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        inertia_x = ca.substitute(inertia, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        dmom_ds_x = ca.substitute(dmom_ds, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        P1, P3 = mom_x[0], mom_x[1]
        sth, cth = ca.sin(theta), ca.cos(theta)
        rhs = ca.vertcat(
            -P3 * q - m_0 * g * sth + F1_h,
            P1 * q + m_0 * g * cth + F3_h,
            P3 * v1 - P1 * v3 - m_s * g * (r_s1 * cth + r_s3 * sth) - m_p * g * (r_p1 * cth + r_p3 * sth) + M_h,
        )
        s_dot = ca.vertcat(r_p1_dot, accel, m_b_dot)
        w_dot = ca.solve(inertia_x, rhs - ca.mtimes(dmom_ds_x, s_dot))

        x_dot = v1 * cth + v3 * sth
        z_dot = -v1 * sth + v3 * cth
        xdot = ca.vertcat(x_dot, z_dot, q, w_dot, *actuator_rates)

        T_x = ca.substitute(T, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        potential = (-m_0 * g * z
                     - m_s * g * (-r_s1 * sth + r_s3 * cth) - m_p * g * (-r_p1 * sth + r_p3 * cth))
        y = ca.vertcat(x[0], z, theta, q, alpha, theta - alpha, V, z_dot, m_0, x[6], x[7])

        self.f = ca.Function("f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.h = ca.Function("h", [x, u, p], [y], ["x", "u", "p"], ["y"])
        self.energy = ca.Function("energy", [x, u, p], [T_x + potential], ["x", "u", "p"], ["E"])

    # -------------------------------------------------------------- numeric
    def rhs(self, x: np.ndarray, u: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """``f(x, u, p)`` evaluated numerically, shape (nx,); ``p`` defaults to ``p0``."""
        return np.asarray(self.f(x, u, self.p0 if p is None else p)).ravel()

    def output(self, x: np.ndarray, u: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """``h(x, u, p)`` evaluated numerically, shape (ny,)."""
        return np.asarray(self.h(x, u, self.p0 if p is None else p)).ravel()

    def with_params(self, params: Params) -> GliderModel:
        """A model of the same structure with another parameter set."""
        return GliderModel(params, hydrodynamics=self.hydrodynamics)
