"""The pose service's configuration (`service/default.yaml`), typed and validated before anything starts."""

from __future__ import annotations

import ipaddress
from pathlib import Path

import msgspec
import yaml

from maris_vision.errors import MarisError, one_line
from maris_vision.paths import DEFAULT_RIG, PROJECT_ROOT
from maris_vision.perception.tracker import SWITCHES, TrackerConfig

DEFAULT_CONFIG = PROJECT_ROOT / "service" / "default.yaml"
CONFIG_SCHEMA = 1


class Ports(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """TCP ports of the three sockets (0: the system picks a free one)."""

    frames: int = 5560
    poses: int = 5561
    control: int = 5562


class ServiceConfig(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """Everything `maris serve` needs besides its frame source."""

    schema: int = CONFIG_SCHEMA
    bind: str = "127.0.0.1"
    ports: Ports = Ports()
    object: str = "pipe_orange"
    rig: str = str(DEFAULT_RIG)
    tracker: dict[str, bool] = {}
    heartbeat_s: float = 1.0
    pose_queue_per_subscriber: int = 100
    keys: str | None = None
    authorized_clients: str | None = None

    @property
    def loopback(self) -> bool:
        """Whether the service binds to a loopback address only."""
        return self.bind == "localhost" or ipaddress.ip_address(self.bind).is_loopback

    def tracker_config(self) -> TrackerConfig:
        """The TrackerConfig with this file's switches."""
        return TrackerConfig.with_switches(**self.tracker)

    def endpoint(self, port: int) -> str:
        """The ZeroMQ address to bind for a port."""
        return f"tcp://{self.bind}:{port if port else '*'}"


def load_config(path: str | Path | None = None, **overrides) -> ServiceConfig:
    """Read and validate a service config (the default one when `path` is None); `overrides` replace keys."""
    path = Path(path) if path is not None else DEFAULT_CONFIG
    if not path.is_file():
        raise MarisError("service config not found", path)
    try:
        doc = yaml.safe_load(path.read_text()) or {}
        if not isinstance(doc, dict):
            raise MarisError("a service config must be a mapping of keys", path)
        doc |= {k: v for k, v in overrides.items() if v is not None}
        for key in ("rig", "keys", "authorized_clients"):
            if isinstance(doc.get(key), str):
                doc[key] = str((path.parent / doc[key]).resolve())
        if isinstance(doc.get("object"), str) and ("/" in doc["object"] or Path(doc["object"]).suffix):
            doc["object"] = str((path.parent / doc["object"]).resolve())
        config = msgspec.convert(doc, ServiceConfig)
    except yaml.YAMLError as exc:
        raise MarisError(f"malformed YAML: {one_line(exc)}", path) from exc
    except msgspec.ValidationError as exc:
        raise MarisError(f"invalid service config: {exc}", path) from exc
    _check(config, path)
    return config


def _check(config: ServiceConfig, path: Path) -> None:
    """The constraints msgspec's types cannot say."""
    if config.schema != CONFIG_SCHEMA:
        raise MarisError(f"config schema {config.schema} is not supported (expected {CONFIG_SCHEMA})", path)
    unknown = set(config.tracker) - set(SWITCHES)
    if unknown:
        raise MarisError(f"unknown tracker switch {sorted(unknown)}; known: {list(SWITCHES)}", path)
    try:
        loopback = config.loopback
    except ValueError:
        raise MarisError(f"bind address {config.bind!r} is not an IP address", path) from None
    if not loopback and config.keys is None:
        raise MarisError(f"binding to {config.bind} (not loopback) requires CurveZMQ keys: `maris keys generate`, then `keys:` or --keys", path)
    ports = [config.ports.frames, config.ports.poses, config.ports.control]
    if any(not 0 <= p <= 65535 for p in ports):
        raise MarisError(f"ports must be in 0..65535, got {ports}", path)
    if len({p for p in ports if p}) != len([p for p in ports if p]):
        raise MarisError(f"the three ports must differ, got {ports}", path)
    if config.heartbeat_s <= 0 or config.pose_queue_per_subscriber < 1:
        raise MarisError("heartbeat_s must be > 0 and pose_queue_per_subscriber >= 1", path)
    if not Path(config.rig).is_file():
        raise MarisError(f"rig file {config.rig} not found", path)
