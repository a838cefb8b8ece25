"""CurveZMQ: loopback by default, keys required off loopback, clients without the server's key refused and counted."""

import time

import pytest
from service_helpers import connect, start_service

from maris_vision.errors import MarisError
from maris_vision.service.client import PoseClient, ServiceUnavailable
from maris_vision.service.config import Ports, load_config
from maris_vision.service.protocol import StatusRequest
from maris_vision.service.security import ClientCurve, generate_keys


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    out = tmp_path_factory.mktemp("keys")
    written = generate_keys(out)
    assert {p.name for p in written} == {"server.key", "server.key_secret", "client.key", "client.key_secret"}
    return out


def test_default_config_binds_loopback_and_off_loopback_needs_keys(smoke):
    assert load_config().bind == "127.0.0.1"
    with pytest.raises(MarisError, match="requires CurveZMQ keys"):
        load_config(bind="0.0.0.0")


def test_keys_are_not_overwritten(keys):
    with pytest.raises(MarisError, match="not overwriting"):
        generate_keys(keys)


def test_client_without_the_server_key_is_refused_and_counted(keys, smoke_config):
    config = load_config(bind="0.0.0.0", keys=str(keys), ports={"frames": 0, "poses": 0, "control": 0}, rig=smoke_config.rig)
    service = start_service(config)
    try:
        curve = ClientCurve.load(keys / "server.key", keys / "client.key_secret")
        with connect(service, curve=curve) as trusted:
            assert trusted.control.status().refused_connections == 0
            wrong = ClientCurve.load(keys / "client.key", keys / "client.key_secret")  # a key that is not the server's
            for curve in (None, wrong):  # no CurveZMQ at all, then the wrong server key
                with PoseClient(ports=Ports(**service.ports), curve=curve) as outsider, pytest.raises(ServiceUnavailable):
                    outsider.control.request(StatusRequest(), timeout_s=1.0)
            time.sleep(0.3)
            status = trusted.control.status()
            assert status.refused_connections >= 2 and status.errors == 0
    finally:
        service.stop()
        service.join(timeout=10)
