"""Shared fixtures: the packaged turbine, its model and the baseline schedule."""

import pytest

from tlac_core.control.baseline import load_controller, schedule_for
from tlac_core.turbine.definition import load_turbine
from tlac_core.turbine.model import TurbineModel


@pytest.fixture(scope="session")
def turbine():
    return load_turbine()


@pytest.fixture(scope="session")
def model(turbine):
    return TurbineModel(turbine)


@pytest.fixture(scope="session")
def schedule(turbine):
    return schedule_for(load_controller(), turbine.generator.efficiency)
