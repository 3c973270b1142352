"""Shared fixtures: the two preset models, built once per test session."""

from __future__ import annotations

import pytest

from plant import GliderModel, load_params


@pytest.fixture(scope="session")
def htauv_model() -> GliderModel:
    return GliderModel(load_params("htauv"))


@pytest.fixture(scope="session")
def slocum_model() -> GliderModel:
    return GliderModel(load_params("slocum"))
