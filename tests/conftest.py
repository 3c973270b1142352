"""Shared fixtures, each built once per test session: the two preset models, the FMU variants and the
open-loop case of the FMU checks."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from plant import GliderModel, load_params


@pytest.fixture(scope="session")
def htauv_model() -> GliderModel:
    return GliderModel(load_params("htauv"))


@pytest.fixture(scope="session")
def slocum_model() -> GliderModel:
    return GliderModel(load_params("slocum"))


@pytest.fixture(scope="session")
def built_fmu(tmp_path_factory) -> Callable[..., Path]:
    """``built_fmu(model, fmi_version, interface="both", step_size=...)``: the path of that FMU variant,
    built at most once per session (:func:`fmu_support.fmu_variant`)."""
    from fmu_support import fmu_variant  # FMPy and the FMU export only for the tests that ask

    return functools.partial(fmu_variant, tmp_path_factory)


@pytest.fixture(scope="session")
def htauv_open_loop(htauv_model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, x0, U)`` of the HTAUV open-loop FMU checks (:func:`fmu_support.open_loop_case`)."""
    from fmu_support import open_loop_case

    return open_loop_case(htauv_model)
