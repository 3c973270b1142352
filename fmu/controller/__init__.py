"""The MPC as a Co-Simulation FMU (FMI 2.0 and 3.0) around the generated C core, and the Python side that
drives such an FMU as a mission controller.

* :mod:`fmu.controller.core` -- the core's sources and name tables (:mod:`controller.mpc.export`);
* :mod:`fmu.controller.layout` -- the FMU's variables;
* :mod:`fmu.controller.description` -- ``modelDescription.xml``, ``buildDescription.xml``, the C tables;
* :mod:`fmu.controller.build` -- compiling and packaging (:func:`build_controller_fmu`).
"""
