"""Calibration from flight logs: the parameters that make the model glide as the vehicle did.

What glider operators do with their own dives (the steady-flight calibration of Slocums), for any vehicle
of the toolkit::

    model = GliderModel(params)
    log = read_log("dives.csv", model)                    # t, z or p, theta, the buoyancy state, ...
    cal = calibrate(log, params, ["hydrodynamics.KD0", "hydrodynamics.KL", "body.displaced_mass"])
    print(cal.format_table())                             # values, standard errors, correlations, RMS
    save_params(cal.fitted, "fitted.toml")
    plot_calibration(cal, "calibration.png")

* :mod:`plant.calibration.log` reads and checks the log (:func:`read_log`);
* :mod:`plant.calibration.segments` finds its steady dives and climbs (:func:`find_segments`, the rule
  :class:`SegmentRule`);
* :mod:`plant.calibration.fit` fits the named parameters so that the model's steady glides
  (:func:`plant.trim.steady_glide`) at each segment's buoyancy state, depth and elevator match its vertical
  speed, speed through the water and pitch (:func:`calibrate`);
* :mod:`plant.calibration.dynamic` fits moment and damping coefficients to the pitch through the transitions
  between the segments, by simulation error with the logged actuators (:func:`fit_dynamic`);
* :mod:`plant.calibration.result` holds the result (:class:`Calibration`) and writes its files;
  :mod:`plant.calibration.plot` draws it (and a dynamic fit);
* :mod:`plant.calibration.synth` simulates logs of known truth to validate on (:func:`synthetic_log`).
"""

from plant.calibration.dynamic import DynamicFit, fit_dynamic
from plant.calibration.fit import PRIOR_SCALES, QUANTITIES, calibrate, check_names, glide_of, predict
from plant.calibration.log import MIN_LOG_ROWS, OPTIONAL_COLUMNS, FlightLog, log_columns, read_log
from plant.calibration.plot import plot_calibration, plot_dynamic
from plant.calibration.result import Calibration
from plant.calibration.segments import MIN_SEGMENT_SAMPLES, Segment, SegmentRule, find_segments
from plant.calibration.synth import LogNoise, synthetic_log, yo_holds

__all__ = [
    "MIN_LOG_ROWS", "MIN_SEGMENT_SAMPLES", "OPTIONAL_COLUMNS", "PRIOR_SCALES", "QUANTITIES", "Calibration",
    "DynamicFit", "FlightLog", "LogNoise", "Segment", "SegmentRule", "calibrate", "check_names", "find_segments",
    "fit_dynamic", "glide_of", "log_columns", "plot_calibration", "plot_dynamic", "predict", "read_log",
    "synthetic_log", "yo_holds",
]
