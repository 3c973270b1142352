"""The ``htauv`` command line: a thin layer over :mod:`plant`, :mod:`controller` and :mod:`fmu`."""
