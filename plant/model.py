"""The vertical-plane glide model in CasADi: the single source of truth.

Frames and signs (as in the source paper): body frame with its origin at the
centre of buoyancy (CB), x forward, z down; pitch ``theta`` positive nose-up;
angle of attack ``alpha = atan2(v3, v1)``; glide angle ``zeta = theta - alpha``
(negative while diving); elevator ``delta`` positive trailing edge down.

Derivation
----------
The system is the rigid hull (static mass ``m_s`` with its CG at ``r_s``,
pitch inertia ``J2`` about the CB including added inertia), the ballast water
``m_b`` at ``r_w`` (the CB unless the parameters say otherwise), the added mass
of the fluid ``M_f = diag(m_f1, m_f3)`` and one internal moving mass ``m_p`` at
``r_p = (r_p1, r_p3)`` whose motion along x is prescribed by its actuator. With ``v = (v1, v3)`` and ``omega = q`` the
kinetic energy of hull, fluid and moving mass is (seed eqs 23-26)::

    T = 1/2 m_s |v|^2 + m_s v . (omega x r_s) + 1/2 J2 q^2 + 1/2 m_b |v + omega x r_w|^2
      + 1/2 (m_f1 v1^2 + m_f3 v3^2) + 1/2 m_p |v + omega x r_p + r_p_dot|^2

The body-frame momenta are its gradients, ``P = dT/dv`` and ``Pi = dT/domega``
(eqs 28-30), and they obey Kirchhoff's equations (eqs 19-20)::

    P_dot  = P x omega + F,        F = m_0 g R^T k + F_hydro
    Pi_dot = Pi x omega + P x v + tau,
    tau    = r_s x m_s g R^T k + r_p x m_p g R^T k + r_w x m_b g R^T k + M_hydro

with the net buoyancy ``m_0 = m_s + m_p + m_b - m`` (``m``: displaced mass at the depth).
``P`` and ``Pi`` are affine in ``(v1, v3, q)``; differentiating them along the
prescribed motion of ``r_p1`` and ``m_b`` and solving for the accelerations
gives the state equations. The model builds exactly this with CasADi (``T`` is
written once, its gradients and their time derivatives are taken
symbolically), so no hand-expanded copy of the equations exists.

Written out for ``r_s = (r_s1, r_s3)``, ``P_p = m_p (v1 + q r_p3 + r_p1_dot,
v3 - q r_p1)``, ``m_1 = m_s + m_b + m_f1``, ``m_3 = m_s + m_b + m_f3`` and the ballast at the CB::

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
   change sign with the deflection, so it is ``K_Ddelta * |delta| * V^2``
   (``elevator.drag_form = "abs"``), or the smooth ``K_Ddelta * delta^2 * V^2`` (``"square"``).
6. A pitch-damping moment is added to eq 58 (the CFD tables are steady and cannot
   show it; without it the pitch mode is barely damped): ``Kq q V^2``
   (``hydrodynamics.damping_form = "qV2"``) or, as strip theory gives, ``Kq q V V_d`` (``"qV"``),
   plus the cross-flow damping of the pitch rate itself, ``Kqq q |q|``, the one left at rest.
7. Eqs 42-45 and 48-53 are right as printed (eq 43: ``z_dot = -v1 sin(theta) +
   v3 cos(theta)``, z down).

Beyond the seed
---------------
* Hydrodynamics at any angle and from rest (:mod:`plant.hydro.forces`): eqs 56-58 up to the stall
  angle, blending into cross-flow drag beyond; the forces and their Jacobian vanish at rest.
  The Munk moment ``(m_f3 - m_f1) v1 v3`` stays explicit (it is in ``P3 v1 - P1 v3``), so the
  hydrodynamic moment ``M_DL`` is the viscous part only: a steady CFD moment minus the Munk moment.
* The water column (:mod:`plant.water`): the net buoyancy uses the density and the hull's
  (compressed, thermally expanded) volume at the vehicle's depth, ``m_0(z) = m_s + m_p + m_b -
  m_disp(z)``; the ballast water keeps the density it was taken in with, the surface's (its own
  change over depth, a few grams, is left out).
* Currents: the velocities ``v1, v3`` are relative to the water, so the hydrodynamics see them
  directly, and the path over ground adds the water velocity ``(u_c(z), w_c)``. A uniform current
  is a Galilean change of frame: the glide through the water is exactly that in still water. Where
  the current changes with depth the water frame accelerates along the path by
  ``a_c = (du_c/dz) z_dot``: the rigid masses feel ``-m a_c`` at their centres, the displaced water
  the fluid's own acceleration ``a_f = (du_c/dz) w_c`` (Froude-Krylov), and the added mass the
  difference of the two, ``M_f (a_f - a_c)`` (Auton, Hunt & Prud'homme, J. Fluid Mech. 197, 1988:
  the added mass reacts to the body's acceleration relative to the fluid's, not relative to the
  water frame's); the shear's vorticity (its lift) is neglected.
* The ballast water sits at ``r_w = (piston.water_x, piston.water_z)`` (default the CB, the
  paper's assumption): it enters ``T`` and the gravity moment there.
* ``hydrodynamics.form = "coefficients"``: the K values are dimensionless, scaled by
  ``rho(z)/2 * reference_area`` (``* reference_length`` for moments).

Actuators
---------
Elevator: the command is clipped to the angle limit and followed by a
first-order servo whose rate is clipped to the rate limit. Piston (HTAUV),
sliding mass and ballast pump (Slocum): the input is a speed command, clipped to
the speed limit and faded out over the last ``END_STOP_TIME_CONSTANT`` seconds
of travel before a stroke end (``min(v, (hi - s)/tau)``), so the position
approaches but never passes its limits. The moving mass's acceleration needed
in ``dP/dt`` is the derivative of that gated speed along the motion (exact for
commands held constant between samples, as a zero-order hold gives). Each vehicle's mechanism -- which
actuator state moves the mass and which sets the ballast -- is written in :mod:`plant.mechanisms`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from plant import water
from plant.actuation import Actuation
from plant.hydro import SHAPE_KEYS, at_rest_zero, body_force, damping_moment, force_coefficients
from plant.mechanisms import END_STOP_TIME_CONSTANT
from plant.params import ROLE_COEFFICIENT, ParameterSpec, Params, elevator_drag_form, parameter_specs, vehicle_of
from plant.params.vehicles import known_signals
from plant.propulsion import propulsion_power, pumping_power, thrust_rate
from plant.signals import (
    ENERGY_STATES,
    HTAUV_INPUTS,
    HTAUV_OUTPUTS,
    HTAUV_STATES,
    POSITION,
    RATE,
    SLOCUM_INPUTS,
    SLOCUM_OUTPUTS,
    SLOCUM_STATES,
    Actuator,
    Signal,
    SignalNames,
    vehicle_signals,
)

__all__ = [
    "END_STOP_TIME_CONSTANT", "HTAUV_INPUTS", "HTAUV_OUTPUTS", "HTAUV_STATES", "POSITION", "RATE",
    "SLOCUM_INPUTS", "SLOCUM_OUTPUTS", "SLOCUM_STATES", "Actuator", "GliderModel", "Signal",
    "SignalNames", "known_signals",
]


class GliderModel(Actuation):
    """The nonlinear vertical-plane glide model of one parameter set.

    Parameters
    ----------
    params : HtauvParams or SlocumParams
        The parameter set; its vehicle (:attr:`vehicle`) gives the mechanism and the capabilities. Its
        numeric values become the default of the
        symbolic parameter vector ``p`` (``self.p0``); its options (elevator drag and damping
        forms, hydrodynamic form) and the length of its density table set the equations.
    hydrodynamics : bool, default True
        With ``False`` lift, drag, hydrodynamic moment and pitch damping are
        dropped (used to check energy conservation).

    Attributes
    ----------
    vehicle : plant.params.vehicles.Vehicle
        The vehicle of ``params``: what it is made of and can do.
    f : casadi.Function
        ``xdot = f(x, u, p)``, shapes (nx,), (nu,), (n_params,) -> (nx,).
    f_side : casadi.Function
        ``xdot = f_side(x, u, p, side)``: ``f`` with the elevator drag's ``|delta|`` taken at ``delta = 0``
        as its branch ``side * delta`` (``side`` = +1 or -1): equal to ``f`` everywhere, and its Jacobian
        at ``delta = 0`` is the one-sided one on that side (:func:`plant.linearize.linearize`).
    h : casadi.Function
        ``y = h(x, u, p)`` -> (ny,).
    energy : casadi.Function
        ``E = energy(x, u, p)``: kinetic energy of hull, added mass and moving
        mass plus the potential energy of gravity and buoyancy (J).
    hydro_loads : casadi.Function
        ``(F1, F3, M, M_munk) = hydro_loads(x, u, p)``: body-frame hydrodynamic force (N), viscous moment
        (N m, damping included) and the Munk moment ``(m_f3 - m_f1) v1 v3`` (N m) a CFD moment adds.
    states, inputs, outputs, parameters : tuple of Signal
        Ordered names, units and descriptions.
    parameter_specs : tuple of ParameterSpec
        The parameters with their metadata (range, role, tunability), in the order of ``p``.
    p0 : numpy.ndarray
        Parameter values of ``params``, shape (n_params,).
    """

    def __init__(self, params: Params, *, hydrodynamics: bool = True) -> None:
        self.vehicle = vehicle_of(params)
        self.params = params
        self.hydrodynamics = bool(hydrodynamics)
        self.kind = params.kind
        self.parameter_specs: tuple[ParameterSpec, ...] = parameter_specs(params)
        self.parameters = tuple(Signal(s.name, s.unit, s.description) for s in self.parameter_specs)
        self.p0 = np.array([s.value for s in self.parameter_specs], dtype=float)
        self.states, self.inputs, self.outputs = vehicle_signals(self.vehicle.signals, self.has_thruster)
        self._build()

    @property
    def drag_form(self) -> str:
        """The elevator drag's form, ``"abs"`` or ``"square"`` (``"abs"`` without an elevator)."""
        return elevator_drag_form(self.params)

    def hydro_coefficients(self, p: np.ndarray | None = None, depth: float = 0.0) -> dict[str, float]:
        """The mapping :func:`plant.hydro.force_coefficients` takes, from ``p`` (default ``p0``).

        The coefficients (parameters of role :data:`~plant.params.ROLE_COEFFICIENT`, by key: ``"KL"``,
        ``"KD_delta"``, ...) in dimensional form (with ``hydrodynamics.form = "coefficients"`` scaled by
        the density at ``depth``), and the large-angle and damping keys :data:`plant.hydro.SHAPE_KEYS`.
        """
        pv = self._p(p)
        scale = [float(v) for v in self.hydro_scale(depth, pv)]
        out = {s.key: float(pv[i]) * scale[s.force == "M"]
               for i, s in enumerate(self.parameter_specs) if s.role == ROLE_COEFFICIENT}
        out.update({key: float(pv[self.parameter_index(f"hydrodynamics.{key}")]) for key in SHAPE_KEYS})
        return out

    def force_coefficients(self, alpha: np.ndarray | float, delta: np.ndarray | float = 0.0,
                           p: np.ndarray | None = None, depth: float = 0.0) -> tuple[np.ndarray, ...]:
        """``(CL, CD, CM)`` of this model's hydrodynamics (no pitch rate), broadcast over ``alpha``, ``delta``."""
        CL, CD, CM = force_coefficients(np.asarray(alpha, dtype=float), np.asarray(delta, dtype=float), 0.0,
                                        self.hydro_coefficients(p, depth), drag_form=self.drag_form)
        return tuple(np.asarray(c, dtype=float) for c in np.broadcast_arrays(CL, CD, CM))

    # ---------------------------------------------------------------- build
    def _build(self) -> None:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", self.n_params)
        side = ca.SX.sym("side")
        magnitude = ca.SX.sym("abs_delta")  # |delta| in the elevator drag, replaced below
        P = {name: p[i] for i, name in enumerate(self.parameter_names)}  # parameters by "section.key"
        rows = len(self.params.environment.density_table)

        _, z, theta, v1, v3, q = (x[i] for i in range(6))
        g = P["environment.g"]
        m_s, r_s1, r_s3 = P["body.static_mass"], P["body.cg_x"], P["body.cg_z"]
        m_p, r_p3 = P["body.moving_mass"], P["body.moving_mass_z"]
        m_f1, m_f3, J2 = P["body.added_mass_x"], P["body.added_mass_z"], P["body.pitch_inertia"]
        rho = water.density(z, P, rows)
        m_disp = water.displaced_mass(z, P, rows)
        u_c, w_c = water.current(z, P)
        sth, cth = ca.sin(theta), ca.cos(theta)
        x_dot = v1 * cth + v3 * sth + u_c  # over ground: through the water plus the water's velocity
        z_dot = -v1 * sth + v3 * cth + w_c

        # Internal coordinates: moving-mass position r_p1 and ballast m_b (at r_w), their rates, and the
        # moving mass's acceleration along the actuator motion, from the vehicle's mechanism.
        mech = self.vehicle.mechanism(x, u, P)
        r_p1, r_p1_dot, m_b, m_b_dot = mech.r_p1, mech.r_p1_dot, mech.m_b, mech.m_b_dot
        r_w1, r_w3, accel, delta = mech.r_w1, mech.r_w3, mech.accel, mech.delta
        actuator_rates, buoyancy_actuator = list(mech.actuator_rates), mech.buoyancy_actuator
        m_0 = m_s + m_p + m_b - m_disp
        thrust = x[self.state_index("thrust")] if self.has_thruster else ca.SX(0)
        thrust_line = P["thruster.z"] if self.has_thruster else ca.SX(0)

        # Kinetic energy as a function of the generalised velocities w and internal coordinates s.
        w = ca.SX.sym("w", 3)  # v1, v3, q
        s = ca.SX.sym("s", 3)  # r_p1, r_p1_dot, m_b
        V1, V3, Q = w[0], w[1], w[2]
        R1, R1d, MB = s[0], s[1], s[2]
        T = (0.5 * m_s * (V1 ** 2 + V3 ** 2) + m_s * Q * (r_s3 * V1 - r_s1 * V3)
             + 0.5 * J2 * Q ** 2 + 0.5 * (m_f1 * V1 ** 2 + m_f3 * V3 ** 2)
             + 0.5 * MB * ((V1 + Q * r_w3) ** 2 + (V3 - Q * r_w1) ** 2)
             + 0.5 * m_p * ((V1 + Q * r_p3 + R1d) ** 2 + (V3 - Q * R1) ** 2))
        mom = ca.gradient(T, w)  # (P1, P3, Pi2)
        inertia = ca.jacobian(mom, w)
        dmom_ds = ca.jacobian(mom, s)

        # Hydrodynamics on the velocity through the water (plant.hydro), as body-frame force and moment.
        V2 = v1 ** 2 + v3 ** 2
        alpha = ca.atan2(v3, v1)
        munk = (m_f3 - m_f1) * v1 * v3
        half_rho_area = 0.5 * rho * P["hydrodynamics.reference_area"]
        coefficients = self.params.hydrodynamics.form == "coefficients"
        scale_F = half_rho_area if coefficients else ca.SX(1)
        scale_M = half_rho_area * P["hydrodynamics.reference_length"] if coefficients else ca.SX(1)
        if self.hydrodynamics:
            k = {spec.key: P[spec.name] * (scale_M if spec.force == "M" else scale_F)
                 for spec in self.parameter_specs if spec.role == ROLE_COEFFICIENT}
            k.update({key: P[f"hydrodynamics.{key}"] for key in SHAPE_KEYS})
            CL, CD, CM = force_coefficients(alpha, delta, 0.0, k, drag_form=self.drag_form,
                                            abs_delta=magnitude)
            F1_h, F3_h = body_force(v1, v3, CL, CD)
            M_h = at_rest_zero(CM * V2, V2) + damping_moment(q, V2, k, self.params.hydrodynamics.damping_form)
        else:
            F1_h = F3_h = M_h = ca.SX(0)

        # The water frame's acceleration along the path where the current changes with depth: a force on
        # the rigid masses at their centres, the fluid's own acceleration on the displaced water, and on
        # the added mass their difference (the earth-x vector is (cos, sin) theta in body axes).
        shear = P["environment.current_x_gradient"]
        a_c, a_f = shear * z_dot, shear * w_c
        rigid = m_s + m_p + m_b
        F_c = m_disp * a_f - rigid * a_c
        F_a1, F_a3 = m_f1 * (a_f - a_c) * cth, m_f3 * (a_f - a_c) * sth
        M_c = -a_c * (m_s * (r_s3 * cth - r_s1 * sth) + m_p * (r_p3 * cth - r_p1 * sth)
                      + m_b * (r_w3 * cth - r_w1 * sth))

        sub_s = ca.vertcat(r_p1, r_p1_dot, m_b)
        sub_w = ca.vertcat(v1, v3, q)
        mom_x = ca.substitute(mom, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        inertia_x = ca.substitute(inertia, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        dmom_ds_x = ca.substitute(dmom_ds, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        P1, P3 = mom_x[0], mom_x[1]
        gravity_moment = -g * (m_s * (r_s1 * cth + r_s3 * sth) + m_p * (r_p1 * cth + r_p3 * sth)
                               + m_b * (r_w1 * cth + r_w3 * sth))
        rhs = ca.vertcat(
            -P3 * q - m_0 * g * sth + F1_h + F_c * cth + F_a1 + thrust,
            P1 * q + m_0 * g * cth + F3_h + F_c * sth + F_a3,
            P3 * v1 - P1 * v3 + gravity_moment + M_h + M_c + thrust_line * thrust,
        )
        s_dot = ca.vertcat(r_p1_dot, accel, m_b_dot)
        w_dot = ca.solve(inertia_x, rhs - ca.mtimes(dmom_ds_x, s_dot))

        # Electric power: thrusters, the buoyancy engine pumping water out at depth, the hotel load.
        powers = [pumping_power(m_b_dot / P["environment.rho"], water.pressure(z, P, rows), P),
                  P["energy.hotel_load"]]
        if self.has_thruster:
            actuator_rates.append(thrust_rate(thrust, u[self.input_index("thrust_cmd")], P))
            powers.insert(0, propulsion_power(thrust, v1, rho, P))
        xdot = ca.vertcat(x_dot, z_dot, q, w_dot, *actuator_rates, *powers)
        # At rest the flow direction is undefined and the speed not differentiable: alpha = 0 and V = 0 there,
        # with zero derivatives (the same values, and no NaN in the Jacobians of h).
        alpha_out, speed_out = at_rest_zero(alpha, V2), at_rest_zero(ca.sqrt(V2), V2)
        energies = [x[self.state_index(sig.name)] for sig in ENERGY_STATES if sig.name in self.state_names]
        y = ca.vertcat(x[0], z, theta, q, alpha_out, theta - alpha_out, speed_out, z_dot, m_0, x[6], x[7],
                       *([thrust] if self.has_thruster else []), *powers, *energies, sum(energies))

        T_x = ca.substitute(T, ca.vertcat(w, s), ca.vertcat(sub_w, sub_s))
        zs = ca.SX.sym("zs")  # depth of integration of the buoyancy's potential energy
        m_0_at = ca.Function("m_0_at", [zs, x, p], [ca.substitute(m_0, z, zs)])
        potential = (-g * water.depth_integral(lambda depth: m_0_at(depth, x, p), z)
                     - g * (m_s * (-r_s1 * sth + r_s3 * cth) + m_p * (-r_p1 * sth + r_p3 * cth)
                            + m_b * (-r_w1 * sth + r_w3 * cth)))

        def with_magnitude(expr: ca.SX, value: ca.SX) -> ca.SX:
            return ca.substitute(expr, magnitude, value)
        absolute = ca.fabs(delta)
        self.f = ca.Function("f", [x, u, p], [with_magnitude(xdot, absolute)], ["x", "u", "p"], ["xdot"])
        one_sided = ca.if_else(delta == 0, side * delta, absolute)  # the same value, one side's derivative at 0
        self.f_side = ca.Function("f_side", [x, u, p, side], [with_magnitude(xdot, one_sided)],
                                  ["x", "u", "p", "side"], ["xdot"])
        self.h = ca.Function("h", [x, u, p], [y], ["x", "u", "p"], ["y"])
        self.energy = ca.Function("energy", [x, u, p], [with_magnitude(T_x + potential, absolute)],
                                  ["x", "u", "p"], ["E"])
        self.hydro_loads = ca.Function("hydro_loads", [x, u, p],
                                       [with_magnitude(v, absolute) for v in (F1_h, F3_h, M_h, munk)],
                                       ["x", "u", "p"], ["F1", "F3", "M", "M_munk"])
        act = ca.SX.sym("actuator")
        self.net_buoyancy_function = ca.Function("net_buoyancy", [act, z, p], [ca.substitute(m_0, buoyancy_actuator,
                                                                                          act)])
        self.hydro_scale = ca.Function("hydro_scale", [z, p], [scale_F, scale_M], ["z", "p"], ["force", "moment"])
        self.mass_moment = ca.Function("mass_moment", [x, p], [m_s * r_s1 + m_p * r_p1 + m_b * r_w1,
                                                              m_s * r_s3 + m_p * r_p3 + m_b * r_w3])

    # -------------------------------------------------------------- numeric
    def rhs(self, x: np.ndarray, u: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """``f(x, u, p)`` evaluated numerically, shape (nx,); ``p`` defaults to ``p0``."""
        return np.asarray(self.f(x, u, self._p(p))).ravel()

    def output(self, x: np.ndarray, u: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """``h(x, u, p)`` evaluated numerically, shape (ny,)."""
        return np.asarray(self.h(x, u, self._p(p))).ravel()

    def with_params(self, params: Params) -> GliderModel:
        """A model of the same structure with another parameter set."""
        return GliderModel(params, hydrodynamics=self.hydrodynamics)
