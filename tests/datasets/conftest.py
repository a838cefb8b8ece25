"""The smoke dataset, rendered once per test session for the dataset tests that read one."""

import pytest

from maris_vision.datasets.generator import generate
from maris_vision.datasets.spec import load_spec


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke")
    assert generate("smoke", out, workers=1) == load_spec("smoke").scenes
    return out
