"""The pose service's wire protocol: msgspec structs encoded as msgpack, schema version 1.

Every message is one msgpack map with `schema` (the protocol version), `type` (which struct) and
`seq`. Schema evolution: within a version, fields are only ever added, always with a default, so an
older reader ignores them and a newer reader fills them in; anything else (a field removed,
renamed or retyped) raises `SCHEMA`. A listed string's values (the pose's `state`) may grow within a
version, each added value documented; a reader treats one it does not know as `lost`. A message
whose `schema` is not `SCHEMA` is refused, by name, before its body is read. docs/protocol.md is the reference for clients in other languages.
"""

from __future__ import annotations

import msgspec

SCHEMA = 1

# PUB topics: every PUB message is two frames, [topic, msgpack body], so a subscriber can filter.
TOPIC_POSE = b"pose"
TOPIC_HEARTBEAT = b"heartbeat"
TOPIC_REJECTED = b"rejected"

IMAGE_ENCODINGS = ("rgb8", "png", "jpeg")


class Message(msgspec.Struct, tag_field="type", kw_only=True):
    """Fields every message carries."""

    schema: int = SCHEMA
    seq: int = 0


class Image(msgspec.Struct, kw_only=True):
    """One camera image: raw RGB (row-major H x W x 3 bytes) or a PNG/JPEG file's bytes."""

    encoding: str  # one of IMAGE_ENCODINGS
    width: int
    height: int
    data: bytes


class RobotState(msgspec.Struct, kw_only=True):
    """The robot's reported state at acquisition, as in the datasets' scene_robot.json."""

    joint_names: list[str]
    joint_angles: list[float]  # rad, same order as joint_names
    vehicle_position_m: list[float]  # navigation's T_world_vehicle, translation
    vehicle_quat_xyzw: list[float]  # navigation's T_world_vehicle, rotation


class Frame(Message, tag="frame"):
    """A stereo frame with the robot state: client -> service, on the frames socket."""

    stamp_acquired_ns: int
    left: Image
    right: Image
    robot: RobotState


class FramedPose(msgspec.Struct, kw_only=True):
    """The object's pose in a named frame: p_frame = R(quat) p_obj + position."""

    frame_id: str
    position_m: list[float]
    quat_xyzw: list[float]


class Pose(Message, tag="pose"):
    """The tracker's answer to one processed frame: service -> subscribers, topic `pose`."""

    frame_seq: int  # the `seq` of the frame it answers
    stamp_acquired_ns: int  # copied from that frame
    stamp_published_ns: int  # wall clock (Unix epoch) when sent
    object_id: str
    state: str  # one of TRACKER_STATES (maris_vision/estimate.py); `held` added within schema 1 (docs/protocol.md)
    confidence: float  # in [0, 1]; high means a small error
    frame_id: str = "cam_left"
    position_m: list[float] | None = None  # None until the object was found once
    quat_xyzw: list[float] | None = None
    covariance: list[float] = []  # 36 values, row-major 6x6, x y z rx ry rz in cam_left
    in_vehicle: FramedPose | None = None  # the same pose in the vehicle frame
    latency_ms: dict[str, float] = {}  # per tracker stage, plus `queue` and `total`
    reason: str = ""  # why the estimate is not trusted, if it is not


class Rejected(Message, tag="rejected"):
    """A frame the service refused (nothing computed from it): service -> subscribers, topic `rejected`."""

    frame_seq: int  # -1 when the frame could not be read far enough to know it
    reason: str


class Latency(msgspec.Struct, kw_only=True):
    """Frame received to pose published, over the last frames (ms)."""

    p50: float = 0.0
    p90: float = 0.0
    p99: float = 0.0
    max: float = 0.0
    count: int = 0


class Status(msgspec.Struct, kw_only=True):
    """The service's counters and state."""

    uptime_s: float
    object_id: str
    tracker_state: str
    frames_in: int
    frames_processed: int
    frames_dropped: int  # replaced by a newer frame before the tracker took them
    frames_rejected: int
    requests_rejected: int  # malformed control requests
    refused_connections: int  # failed handshakes (e.g. CurveZMQ without the server's key)
    poses_published: int
    errors: int  # internal errors caught and logged (should stay 0)
    latency_ms: Latency
    last_rejection: str = ""
    source: str = ""  # the built-in frame source, if any
    recording: str = ""  # the MCAP file being written, if any


class Heartbeat(Message, tag="heartbeat"):
    """Sent at 1 Hz on PUB, topic `heartbeat`, whatever the load."""

    stamp_ns: int
    status: Status


class StatusRequest(Message, tag="status"):
    """Ask for the service's Status."""


class SelectTarget(Message, tag="select_target"):
    """Track another object: a bundled object's name or a mesh file's path on the service's machine."""

    object: str


class Reset(Message, tag="reset"):
    """Forget the current pose: the tracker searches again."""


class Shutdown(Message, tag="shutdown"):
    """Stop the service (it replies first)."""


class Reply(Message, tag="reply"):
    """The answer to every control request."""

    ok: bool
    error: str = ""
    status: Status | None = None


Request = StatusRequest | SelectTarget | Reset | Shutdown
Inbound = Frame  # what the frames socket accepts


class ProtocolError(ValueError):
    """A message that cannot be read: not msgpack, wrong schema version, wrong or missing fields."""


class _Envelope(msgspec.Struct):
    """The part of any message read before its body: version and type."""

    schema: int
    type: str = ""
    seq: int = -1


_envelope = msgspec.msgpack.Decoder(_Envelope)
_decoders = {kind: msgspec.msgpack.Decoder(kind) for kind in (Frame, Pose, Rejected, Heartbeat, Reply, Request)}
_encoder = msgspec.msgpack.Encoder()


def encode(message: msgspec.Struct) -> bytes:
    """One message as msgpack bytes."""
    return _encoder.encode(message)


def envelope(payload: bytes) -> tuple[int, str, int]:
    """(schema, type, seq) of a message, read before its body; raises ProtocolError."""
    try:
        head = _envelope.decode(payload)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ProtocolError(f"not a protocol message: {exc}") from None
    return head.schema, head.type, head.seq


def decode(payload: bytes, kind: type) -> msgspec.Struct:
    """Decode a message as `kind` (a struct or the Request union), checking the schema version first."""
    schema, type_name, _ = envelope(payload)
    if schema != SCHEMA:
        raise ProtocolError(f"schema version {schema} is not supported (this service speaks {SCHEMA})")
    try:
        return _decoders[kind].decode(payload)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ProtocolError(f"bad {type_name or 'message'}: {exc}") from None
