"""`maris serve`: the tracker as a long-running ZeroMQ service.

Sockets (docs/protocol.md): frames come in on a PULL socket, poses, rejections and a 1 Hz
heartbeat go out on a PUB socket, control requests are answered on a REP socket.

Threads, and why:
- the socket thread reads frames as fast as they come, decodes only their envelope and body
  (never images), and leaves each in a one-slot mailbox: a newer frame replaces a waiting one
  (latest-frame-wins, drops counted), so memory stays bounded under any load; it also answers
  control requests, sends the heartbeat and counts failed handshakes from the socket monitors;
- the tracker thread takes the waiting frame, decodes and checks its images and robot state,
  runs the tracker and publishes the pose. Only it touches the tracker; control requests that
  change the tracker reach it as commands.
PUB never blocks: a subscriber that does not read loses messages beyond its high-water mark.
A data problem in a message is counted and answered, never raised out of a thread.
"""

from __future__ import annotations

import logging
import queue
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import msgspec
import numpy as np
import zmq
from zmq.utils.monitor import recv_monitor_message

from maris_vision.errors import MarisError
from maris_vision.objects.model import ObjectModel, load_object
from maris_vision.perception.tracker import Tracker
from maris_vision.rig import StereoRig
from maris_vision.robot import UVMSModel
from maris_vision.service import protocol
from maris_vision.service.config import ServiceConfig
from maris_vision.service.frames import frame_from_message, pose_message
from maris_vision.service.mailbox import LatestMailbox
from maris_vision.service.protocol import (
    Frame,
    Heartbeat,
    Latency,
    ProtocolError,
    Rejected,
    Reply,
    Status,
)
from maris_vision.service.security import ServerCurve

log = logging.getLogger(__name__)

POLL_MS = 50
LATENCY_WINDOW = 2000  # frames the latency percentiles are taken over
COMMAND_TIMEOUT_S = 60.0
HANDSHAKE_FAILURES = zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL | zmq.EVENT_HANDSHAKE_FAILED_AUTH | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL


@dataclass
class Counters:
    """What the service has seen, shared by its threads under one lock."""

    frames_in: int = 0
    frames_processed: int = 0
    frames_rejected: int = 0
    requests_rejected: int = 0
    refused_connections: int = 0
    poses_published: int = 0
    errors: int = 0
    last_rejection: str = ""
    latencies_ms: deque = field(default_factory=lambda: deque(maxlen=LATENCY_WINDOW))
    lock: threading.Lock = field(default_factory=threading.Lock)

    def latency(self) -> Latency:
        """Percentiles of frame-received-to-pose-published over the window."""
        with self.lock:
            values = np.array(self.latencies_ms, float)
        if len(values) == 0:
            return Latency()
        p50, p90, p99 = np.percentile(values, [50, 90, 99])
        return Latency(p50=float(p50), p90=float(p90), p99=float(p99), max=float(values.max()), count=len(values))


@dataclass
class _Received:
    """A decoded frame waiting for the tracker, with when it arrived."""

    message: Frame
    received_ns: int  # time.monotonic_ns() at arrival


class PoseService:
    """The pose service: sockets bound at construction, threads started by `start()`."""

    def __init__(self, config: ServiceConfig, recorder=None, source_name: str = ""):
        """Load the rig, the robot and the tracker for the configured object, then bind the three sockets."""
        self.config = config
        self.rig = StereoRig.load(config.rig)
        self.robot = UVMSModel()
        self.tracker, self.object_id = self._make_tracker(config.object)
        self.recorder = recorder
        self.source_name = source_name
        self.counters = Counters()
        self.mailbox: LatestMailbox[_Received] = LatestMailbox()
        self._commands: queue.Queue[tuple[Callable[[], None], Future]] = queue.Queue()
        self._stop = threading.Event()
        self._started = time.monotonic()
        self._pose_seq = self._heartbeat_seq = 0
        self._pub_lock = threading.Lock()
        self._threads: list[threading.Thread] = []
        self.on_ready: Callable[[PoseService], None] | None = None
        self.context = zmq.Context()
        self.curve = ServerCurve.start(self.context, config.keys, config.authorized_clients) if config.keys else None
        try:
            self._bind()
        except BaseException:
            self._close_sockets()
            raise

    # -- set-up ---------------------------------------------------------------------------------

    def _make_tracker(self, name_or_path: str | ObjectModel) -> tuple[Tracker, str]:
        model = name_or_path if isinstance(name_or_path, ObjectModel) else load_object(name_or_path)
        return Tracker(self.rig, model, self.robot, self.config.tracker_config()), model.name

    def _bind(self) -> None:
        config = self.config
        self.frames = self._socket(zmq.PULL, config.ports.frames, "frames")
        self.frames.rcvhwm = 4  # a few frames queue in ZeroMQ at most; the mailbox decides which one is tracked
        self.poses = self._socket(zmq.PUB, config.ports.poses, "poses")
        self.poses.sndhwm = config.pose_queue_per_subscriber
        self.control = self._socket(zmq.REP, config.ports.control, "control")
        self.monitors = [s.get_monitor_socket(HANDSHAKE_FAILURES) for s in (self.frames, self.poses, self.control)]
        self.ports = {name: int(s.last_endpoint.decode().rsplit(":", 1)[1]) for name, s in
                      (("frames", self.frames), ("poses", self.poses), ("control", self.control))}  # fmt: skip

    def _socket(self, kind: int, port: int, name: str) -> zmq.Socket:
        socket = self.context.socket(kind)
        socket.linger = 0
        if self.curve is not None:
            self.curve.secure(socket)
        endpoint = self.config.endpoint(port)
        try:
            socket.bind(endpoint)
        except zmq.ZMQError as exc:
            socket.close()
            raise MarisError(f"cannot bind the {name} socket to {endpoint}: {exc.strerror}") from None
        return socket

    # -- life cycle -----------------------------------------------------------------------------

    def start(self) -> PoseService:
        """Start the socket and tracker threads."""
        for target, name in ((self._socket_loop, "maris-sockets"), (self._tracker_loop, "maris-tracker")):
            thread = threading.Thread(target=target, name=name, daemon=False)
            thread.start()
            self._threads.append(thread)
        log.info("serving %s: frames %d, poses %d, control %d (%s)", self.object_id, self.ports["frames"], self.ports["poses"],
                 self.ports["control"], "CurveZMQ" if self.curve else "no encryption")  # fmt: skip
        return self

    def stop(self) -> None:
        """Ask the threads to finish (returns at once; `join` waits)."""
        self._stop.set()

    @property
    def running(self) -> bool:
        """Whether any of the service's threads is still alive."""
        return any(thread.is_alive() for thread in self._threads)

    def join(self, timeout: float | None = None) -> None:
        """Wait for the threads, then close sockets, authenticator and recorder."""
        for thread in self._threads:
            thread.join(timeout)
        self._close_sockets()
        if self.recorder is not None:
            self.recorder.close()

    def serve_forever(self) -> None:
        """Run until SIGINT/SIGTERM or a shutdown request (call from the main thread)."""
        previous = {sig: signal.signal(sig, lambda *_: self.stop()) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            self.start()
            if self.on_ready is not None:
                self.on_ready(self)
            while not self._stop.wait(0.2):
                pass
        finally:
            self.stop()
            self.join()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            log.info("service stopped")

    def _close_sockets(self) -> None:
        for socket in [getattr(self, n, None) for n in ("frames", "poses", "control")] + list(getattr(self, "monitors", [])):
            if socket is not None:
                socket.close(linger=0)
        if self.curve is not None:
            self.curve.stop()
        self.context.term()

    # -- frames in ------------------------------------------------------------------------------

    def submit(self, payload: bytes) -> None:
        """Take one encoded Frame message, as from the frames socket (built-in sources call this)."""
        received = time.monotonic_ns()
        with self.counters.lock:
            self.counters.frames_in += 1
        try:
            message = protocol.decode(payload, Frame)
        except ProtocolError as exc:
            seq = _seq_or_unknown(payload)
            self._reject(seq, str(exc))
            return
        self.mailbox.put(_Received(message, received))

    def _reject(self, frame_seq: int, reason: str) -> None:
        """Count a refused frame and tell subscribers why (nothing is computed from it)."""
        log.warning("frame %d rejected: %s", frame_seq, reason)
        with self.counters.lock:
            self.counters.frames_rejected += 1
            self.counters.last_rejection = reason
        self._publish(protocol.TOPIC_REJECTED, Rejected(frame_seq=frame_seq, reason=reason))

    def _publish(self, topic: bytes, message: msgspec.Struct) -> None:
        """Send on PUB (never blocks: PUB drops for a subscriber at its high-water mark)."""
        with self._pub_lock:
            self.poses.send_multipart([topic, protocol.encode(message)], flags=zmq.NOBLOCK)

    # -- the socket thread ----------------------------------------------------------------------

    def _socket_loop(self) -> None:
        poller = zmq.Poller()
        for socket in [self.frames, self.control, *self.monitors]:
            poller.register(socket, zmq.POLLIN)
        next_heartbeat = time.monotonic()
        while not self._stop.is_set():
            try:
                ready = dict(poller.poll(POLL_MS))
                if self.frames in ready:
                    self._drain_frames()
                if self.control in ready:
                    self._answer(self.control.recv())
                for monitor in self.monitors:
                    if monitor in ready:
                        self._count_handshake(monitor)
                if time.monotonic() >= next_heartbeat:
                    next_heartbeat += self.config.heartbeat_s
                    self._heartbeat()
            except Exception:  # a bug must not take the service down; it is logged and counted
                log.exception("socket thread error")
                with self.counters.lock:
                    self.counters.errors += 1

    def _drain_frames(self) -> None:
        """Read every frame waiting on the socket; only the last one stays in the mailbox."""
        while True:
            try:
                parts = self.frames.recv_multipart(zmq.NOBLOCK, copy=True)
            except zmq.Again:
                return
            if len(parts) != 1:
                with self.counters.lock:
                    self.counters.frames_in += 1
                self._reject(-1, f"a frame must be one message part, got {len(parts)}")
                continue
            self.submit(parts[0])

    def _count_handshake(self, monitor: zmq.Socket) -> None:
        event = recv_monitor_message(monitor)
        log.warning("refused a connection: handshake failed (%s)", event.get("endpoint", b"").decode(errors="replace"))
        with self.counters.lock:
            self.counters.refused_connections += 1

    def _heartbeat(self) -> None:
        self._heartbeat_seq += 1
        status = self.status()
        self._publish(protocol.TOPIC_HEARTBEAT, Heartbeat(seq=self._heartbeat_seq, stamp_ns=time.time_ns(), status=status))
        if self.recorder is not None:
            self.recorder.status(status)

    # -- control --------------------------------------------------------------------------------

    def _answer(self, payload: bytes) -> None:
        """Answer one control request (REP must always reply, even to garbage)."""
        try:
            request = protocol.decode(payload, protocol.Request)
        except ProtocolError as exc:
            with self.counters.lock:
                self.counters.requests_rejected += 1
            self.control.send(protocol.encode(Reply(ok=False, error=str(exc))))
            return
        try:
            reply = self._handle(request)
        except MarisError as exc:
            reply = Reply(ok=False, error=str(exc))
        except Exception as exc:  # logged and answered: REP must always reply
            log.exception("control request %s failed", type(request).__name__)
            reply = Reply(ok=False, error=f"internal error: {type(exc).__name__}: {exc}")
        reply.seq = request.seq
        reply.status = self.status()
        self.control.send(protocol.encode(reply))
        if isinstance(request, protocol.Shutdown):
            log.info("shutdown requested")
            self.stop()

    def _handle(self, request: protocol.Request) -> Reply:
        if isinstance(request, protocol.SelectTarget):
            tracker, object_id = self._make_tracker(request.object)  # built here: the tracker thread keeps tracking meanwhile
            self._command(lambda: self._swap_tracker(tracker, object_id))
        elif isinstance(request, protocol.Reset):
            self._command(self.tracker.reset)
        return Reply(ok=True)

    def select_model(self, model: ObjectModel) -> None:
        """Track another object, given as a model (built-in sources use this)."""
        tracker, object_id = self._make_tracker(model)
        self._command(lambda: self._swap_tracker(tracker, object_id))

    def _swap_tracker(self, tracker: Tracker, object_id: str) -> None:
        self.tracker, self.object_id = tracker, object_id
        log.info("now tracking %s", object_id)

    def _command(self, action: Callable[[], None]) -> None:
        """Run `action` on the tracker thread, between frames, and wait for it."""
        done: Future = Future()
        self._commands.put((action, done))
        done.result(timeout=COMMAND_TIMEOUT_S)

    def status(self) -> Status:
        """The counters and state now."""
        latency = self.counters.latency()
        c = self.counters
        with c.lock:
            return Status(
                uptime_s=time.monotonic() - self._started, object_id=self.object_id, tracker_state=self.tracker.state,
                frames_in=c.frames_in, frames_processed=c.frames_processed, frames_dropped=self.mailbox.dropped,
                frames_rejected=c.frames_rejected, requests_rejected=c.requests_rejected, refused_connections=c.refused_connections,
                poses_published=c.poses_published, errors=c.errors, latency_ms=latency, last_rejection=c.last_rejection,
                source=self.source_name, recording="" if self.recorder is None else str(self.recorder.path),
            )  # fmt: skip

    # -- the tracker thread ---------------------------------------------------------------------

    def _tracker_loop(self) -> None:
        while not self._stop.is_set():
            self._run_commands()
            item = self.mailbox.take(timeout=POLL_MS / 1e3)
            if item is None:
                continue
            try:
                self._track(item)
            except Exception:  # a bug must not take the service down; it is logged and counted
                log.exception("tracker thread error on frame %d", item.message.seq)
                with self.counters.lock:
                    self.counters.errors += 1

    def _run_commands(self) -> None:
        while True:
            try:
                action, done = self._commands.get_nowait()
            except queue.Empty:
                return
            try:
                action()
                done.set_result(None)
            except Exception as exc:  # noqa: BLE001 -- handed to the waiting requester, which reports it
                done.set_exception(exc)

    def _track(self, item: _Received) -> None:
        message = item.message
        started = time.monotonic_ns()
        try:
            frame = frame_from_message(message, self.rig.size)
        except ProtocolError as exc:
            self._reject(message.seq, str(exc))
            return
        estimate = self.tracker.process(frame)
        if estimate.refused:
            self._reject(message.seq, estimate.reason)
            return
        self._pose_seq += 1
        published = time.monotonic_ns()
        pose = pose_message(estimate, message, self._pose_seq, self.object_id, self.rig.T_vehicle_cam_left,
                            queue_ms=(started - item.received_ns) / 1e6, total_ms=(published - item.received_ns) / 1e6)  # fmt: skip
        with self.counters.lock:  # counted first: whoever sees the pose sees it counted
            self.counters.frames_processed += 1
            self.counters.poses_published += 1
            self.counters.latencies_ms.append((published - item.received_ns) / 1e6)
        self._publish(protocol.TOPIC_POSE, pose)
        if self.recorder is not None:
            self.recorder.offer(frame, estimate, pose, self.tracker)


def _seq_or_unknown(payload: bytes) -> int:
    """The message's seq if its envelope can be read, else -1."""
    try:
        return protocol.envelope(payload)[2]
    except ProtocolError:
        return -1


def serve(config: ServiceConfig, source=None, recorder=None, on_ready: Callable[[PoseService], None] | None = None) -> None:
    """Run the service until it is stopped, with an optional built-in frame source; `on_ready` once it listens."""
    try:
        service = PoseService(config, recorder=recorder, source_name="" if source is None else source.name)
    except BaseException:
        if recorder is not None:
            recorder.close()
        raise
    service.on_ready = on_ready
    if source is not None:
        source.start(service)
    try:
        service.serve_forever()
    finally:
        if source is not None:
            source.stop()


def ready_line(service: PoseService) -> str:
    """The line `maris serve` prints when it is listening (tests and scripts wait for it)."""
    return f"maris serve ready: frames {service.ports['frames']} poses {service.ports['poses']} control {service.ports['control']}"

