"""The modes the controller flies and what every controller and mission shares.

- :mod:`controller.modes.phases`: the phase (mode) types, their specs and the mission protocol;
- :mod:`controller.modes.sawtooth`: the sawtooth mission (dive and climb, turning at two depths);
- :mod:`controller.modes.interface`: the base every mission controller shares (measurement, projection, log);
- :mod:`controller.modes.mode`: what a mode (a phase's settings table and PID law) and a leg kind are;
- :mod:`controller.modes.legs`: the registry of leg kinds a mission plan flies (glide, descend, inspect,
  hover, surface), which the plan reader, the plan mission and the leg report ask.

This room sits below both :mod:`controller.mpc` and :mod:`controller.missions`, which import it and not
each other.
"""
