"""Fixtures of the service tests: a real pose service on loopback (ephemeral ports) in this process, the smoke
dataset's frames, and clients."""

import pytest
from service_helpers import Stamps, connect, start_service

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.service.config import load_config


@pytest.fixture(scope="session")
def smoke_frames(smoke):
    """(LiveFrame, true T_cam_left_obj) for every frame of the smoke set's first scene."""
    dataset = BopStereoDataset(smoke, "test")
    return [(s.live_frame(), s.gt["left"][0].T_cam_obj) for s in dataset.frames(dataset.scenes()[0])]


@pytest.fixture(scope="session")
def smoke_config(smoke):
    """The default service config on free ports, with the smoke dataset's rig."""
    return load_config(ports={"frames": 0, "poses": 0, "control": 0}, rig=str(smoke / "camera_rig.yaml"))


@pytest.fixture(scope="module")
def service(smoke_config):
    """One running service shared by a module's tests (they read counters as differences)."""
    running = start_service(smoke_config)
    yield running
    running.stop()
    running.join(timeout=10)


@pytest.fixture
def client(service):
    with connect(service) as c:
        yield c


@pytest.fixture(scope="session")
def stamps():
    return Stamps()
