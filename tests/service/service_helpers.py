"""Helpers of the service tests: start a service, connect a client, build frames (good and broken)."""

import dataclasses
import time

import msgspec

from maris_vision.service import protocol
from maris_vision.service.client import PoseClient
from maris_vision.service.config import Ports
from maris_vision.service.server import PoseService

ALL_TOPICS = (protocol.TOPIC_POSE, protocol.TOPIC_HEARTBEAT, protocol.TOPIC_REJECTED)


def start_service(config, **kwargs) -> PoseService:
    """A started service; the caller stops and joins it."""
    return PoseService(config, **kwargs).start()


def connect(service: PoseService, **kwargs) -> PoseClient:
    """A client of `service`, subscribed to every topic, once the subscription is live (a heartbeat came)."""
    client = PoseClient(ports=Ports(**service.ports), topics=ALL_TOPICS, **kwargs)
    assert client.poses.next(protocol.Heartbeat, timeout_s=5.0) is not None, "no heartbeat within 5 s"
    return client


def stamped(frame, stamp_ns: int):
    """A copy of a LiveFrame with another acquisition stamp (to replay frames in increasing time)."""
    return dataclasses.replace(frame, stamp_ns=stamp_ns)


class Stamps:
    """Acquisition stamps that always increase across the tests of a session."""

    def __init__(self):
        self.now = time.time_ns()

    def next(self) -> int:
        self.now += 100_000_000
        return self.now


def frame_payload(frame, seq: int, **changes) -> bytes:
    """A Frame message as a dict (to break it on purpose), encoded."""
    from maris_vision.service.frames import frame_message

    body = msgspec.to_builtins(frame_message(frame, seq), builtin_types=(bytes,))
    body.update(changes)
    return msgspec.msgpack.encode(body)

