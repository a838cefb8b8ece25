"""Shared fixtures of the control tests: one robot model per session."""

import pytest

from maris_vision.robot import UVMSModel


@pytest.fixture(scope="session")
def robot():
    return UVMSModel()
