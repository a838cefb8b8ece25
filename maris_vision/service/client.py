"""Talking to the pose service: publish frames, subscribe to poses, query and control it.

Three small parts, usable alone, and `PoseClient` holding one of each:
- `FramePublisher` (PUSH): `send(frame)` never blocks; a frame the socket cannot take now (no
  service connected, or its queue full) is dropped and counted, as a camera would;
- `PoseSubscriber` (SUB): `receive(timeout)` gives the next pose, heartbeat or rejection;
- `ControlClient` (REQ): `status()`, `select_target()`, `reset()`, `shutdown()`; a request that
  gets no answer in time raises `ServiceUnavailable` and the socket is remade, so the next
  request works as soon as the service is back.
ZeroMQ reconnects by itself: a client outlives a service restart.
"""

from __future__ import annotations

import time
from typing import Self

import zmq

from maris_vision.perception.frame import LiveFrame
from maris_vision.service import protocol
from maris_vision.service.config import Ports
from maris_vision.service.frames import frame_message
from maris_vision.service.protocol import (
    Frame,
    Heartbeat,
    Pose,
    ProtocolError,
    Rejected,
    Reply,
    Status,
)
from maris_vision.service.security import ClientCurve

DEFAULT_PORTS = Ports()
TOPICS = {protocol.TOPIC_POSE: Pose, protocol.TOPIC_HEARTBEAT: Heartbeat, protocol.TOPIC_REJECTED: Rejected}


class ServiceUnavailable(RuntimeError):
    """The service did not answer a control request in time."""


def _socket(context: zmq.Context, kind: int, endpoint: str, curve: ClientCurve | None) -> zmq.Socket:
    socket = context.socket(kind)
    socket.linger = 0
    if curve is not None:
        curve.secure(socket)
    socket.connect(endpoint)
    return socket


class FramePublisher:
    """Sends stereo frames to the service's frames socket."""

    def __init__(self, context: zmq.Context, endpoint: str, curve: ClientCurve | None = None, encoding: str = "rgb8"):
        """Connect a PUSH socket that queues at most one frame and none for a service that is not there."""
        self.socket = _socket(context, zmq.PUSH, endpoint, curve)
        self.socket.sndhwm = 1
        self.socket.immediate = True  # no queueing for a peer that is not connected
        self.encoding = encoding
        self.sent = self.dropped = 0
        self._seq = 0

    def send(self, frame: LiveFrame | Frame, wait_s: float = 0.0) -> int | None:
        """Send one frame (a LiveFrame is encoded with this publisher's encoding); its seq, or None if dropped.

        `wait_s`: how long to wait for the socket to take the frame before dropping it.
        """
        self._seq += 1
        message = frame_message(frame, self._seq, self.encoding) if isinstance(frame, LiveFrame) else frame
        message.seq = self._seq
        return self.send_bytes(protocol.encode(message), self._seq, wait_s)

    def send_bytes(self, payload: bytes, seq: int = -1, wait_s: float = 0.0) -> int | None:
        """Send an already encoded message (or anything else, for tests of the service's defences)."""
        if wait_s > 0:
            self.socket.poll(int(wait_s * 1e3), zmq.POLLOUT)
        try:
            self.socket.send(payload, flags=zmq.NOBLOCK, copy=False)
        except zmq.Again:
            self.dropped += 1
            return None
        self.sent += 1
        return seq


class PoseSubscriber:
    """Receives the service's PUB messages: poses, heartbeats and rejections."""

    def __init__(self, context: zmq.Context, endpoint: str, curve: ClientCurve | None = None,
                 topics: tuple[bytes, ...] = (protocol.TOPIC_POSE,)):  # fmt: skip
        """Connect a SUB socket subscribed to `topics`."""
        self.socket = _socket(context, zmq.SUB, endpoint, curve)
        for topic in topics:
            self.socket.setsockopt(zmq.SUBSCRIBE, topic)

    def receive(self, timeout_s: float) -> Pose | Heartbeat | Rejected | None:
        """The next message, or None after `timeout_s`; ProtocolError if it cannot be read."""
        if not self.socket.poll(int(timeout_s * 1e3)):
            return None
        parts = self.socket.recv_multipart()
        if len(parts) != 2 or parts[0] not in TOPICS:
            raise ProtocolError(f"unexpected PUB message with {len(parts)} parts, topic {parts[0][:20]!r}")
        return protocol.decode(parts[1], TOPICS[parts[0]])

    def next(self, kind: type[Pose | Heartbeat | Rejected], timeout_s: float):
        """The next message of `kind`, skipping others, or None after `timeout_s` without one."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            message = self.receive(left)
            if isinstance(message, kind):
                return message
        return None


class ControlClient:
    """Control requests to the service's REP socket (the lazy-pirate pattern: remake the socket on timeout)."""

    def __init__(self, context: zmq.Context, endpoint: str, curve: ClientCurve | None = None, timeout_s: float = 5.0):
        """Prepare a REQ socket to `endpoint`; each request waits at most `timeout_s`."""
        self.context, self.endpoint, self.curve, self.timeout_s = context, endpoint, curve, timeout_s
        self.socket = _socket(context, zmq.REQ, endpoint, curve)
        self._seq = 0

    def request(self, message: protocol.Request, timeout_s: float | None = None) -> Reply:
        """Send one request and wait for its Reply; ServiceUnavailable if none comes in time."""
        self._seq += 1
        message.seq = self._seq
        self.socket.send(protocol.encode(message))
        if not self.socket.poll(int(1e3 * (timeout_s or self.timeout_s))):
            self.socket.close(linger=0)
            self.socket = _socket(self.context, zmq.REQ, self.endpoint, self.curve)
            raise ServiceUnavailable(f"no reply from {self.endpoint} within {timeout_s or self.timeout_s} s")
        return protocol.decode(self.socket.recv(), Reply)

    def status(self) -> Status:
        """The service's Status."""
        return self._ok(self.request(protocol.StatusRequest())).status

    def select_target(self, name_or_path: str) -> Status:
        """Track another object (a bundled name or a mesh path on the service's machine)."""
        return self._ok(self.request(protocol.SelectTarget(object=name_or_path), timeout_s=60.0)).status

    def reset(self) -> Status:
        """Make the tracker search again."""
        return self._ok(self.request(protocol.Reset())).status

    def shutdown(self) -> Status:
        """Stop the service."""
        return self._ok(self.request(protocol.Shutdown())).status

    @staticmethod
    def _ok(reply: Reply) -> Reply:
        if not reply.ok:
            raise RuntimeError(f"the service refused the request: {reply.error}")
        return reply


class PoseClient:
    """One client of the pose service: frames out, poses in, control."""

    def __init__(self, host: str = "127.0.0.1", ports: Ports = DEFAULT_PORTS, curve: ClientCurve | None = None,
                 topics: tuple[bytes, ...] = (protocol.TOPIC_POSE,), encoding: str = "rgb8"):  # fmt: skip
        """Connect all three sockets (they connect lazily: the service may start later)."""
        self.context = zmq.Context()
        url = f"tcp://{host}:"
        self.frames = FramePublisher(self.context, url + str(ports.frames), curve, encoding)
        self.poses = PoseSubscriber(self.context, url + str(ports.poses), curve, topics)
        self.control = ControlClient(self.context, url + str(ports.control), curve)

    def close(self) -> None:
        """Close the sockets."""
        for socket in (self.frames.socket, self.poses.socket, self.control.socket):
            socket.close(linger=0)
        self.context.term()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

