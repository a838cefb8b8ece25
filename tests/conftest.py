"""Test session set-up: headless rendering for every test, whatever imports mujoco first; shared datasets."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke dataset (datasets/smoke.yaml), rendered once per test session (per xdist worker)."""
    from maris_vision.datasets.generator import generate
    from maris_vision.datasets.spec import load_spec

    out = tmp_path_factory.mktemp("smoke")
    assert generate("smoke", out, workers=1) == load_spec("smoke").scenes
    return out


@pytest.fixture(scope="session")
def random_weights(tmp_path_factory):
    """A weights file of an untrained segmentation network (seeded)."""
    import torch

    from maris_vision.perception import segnet

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("weights") / "segnet.pt"
    segnet.save_weights(segnet.SegNet(), path, {})
    return path
