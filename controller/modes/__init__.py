"""The modes the controller flies and what every controller and mission shares.

- :mod:`controller.modes.phases`: the phase (mode) types, their specs and the mission protocol;
- :mod:`controller.modes.sawtooth`: the sawtooth mission (dive and climb, turning at two depths);
- :mod:`controller.modes.interface`: the base every mission controller shares (measurement, projection, log).

This room sits below both :mod:`controller.mpc` and :mod:`controller.missions`, which import it and not
each other.
"""
