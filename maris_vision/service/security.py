"""CurveZMQ keys for the pose service: generate, load, and apply them to sockets.

`maris keys generate --out DIR` writes a server and a client key pair as ZeroMQ certificate files
(`server.key` public, `server.key_secret` secret; the same for `client`). The service loads
`server.key_secret`; a client needs `server.key` (the server's public key) and a key pair of its
own. With `authorized_clients` the service accepts only clients whose public keys are in that
folder; without it, any client that knows the server's public key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.thread import ThreadAuthenticator

from maris_vision.errors import MarisError


def generate_keys(out_dir: str | Path) -> list[Path]:
    """Write server and client certificate pairs into `out_dir`; refuses to overwrite existing keys."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("server", "client"):
        if (out_dir / f"{name}.key_secret").exists():
            raise MarisError(f"{name}.key_secret already exists; not overwriting keys", out_dir)
        public, secret = zmq.auth.create_certificates(out_dir, name)
        Path(secret).chmod(0o600)
        written += [Path(public), Path(secret)]
    return written


def load_key_pair(path: str | Path) -> tuple[bytes, bytes]:
    """(public, secret) from a `.key_secret` certificate file."""
    path = Path(path)
    if not path.is_file():
        raise MarisError("secret key file not found", path)
    try:
        public, secret = zmq.auth.load_certificate(path)
    except (ValueError, OSError) as exc:
        raise MarisError(f"not a ZeroMQ certificate: {exc}", path) from None
    if secret is None:
        raise MarisError("this certificate holds no secret key (use the .key_secret file)", path)
    return public, secret


def load_public_key(path: str | Path) -> bytes:
    """The public key from a `.key` (or `.key_secret`) certificate file."""
    path = Path(path)
    if not path.is_file():
        raise MarisError("public key file not found", path)
    try:
        return zmq.auth.load_certificate(path)[0]
    except (ValueError, OSError) as exc:
        raise MarisError(f"not a ZeroMQ certificate: {exc}", path) from None


@dataclass
class ServerCurve:
    """The server's side of CurveZMQ: its key pair and the authenticator that checks clients."""

    public: bytes
    secret: bytes
    authenticator: ThreadAuthenticator

    @classmethod
    def start(cls, context: zmq.Context, keys_dir: str | Path, authorized_clients: str | Path | None) -> ServerCurve:
        """Load `keys_dir/server.key_secret` and start the ZAP authenticator."""
        public, secret = load_key_pair(Path(keys_dir) / "server.key_secret")
        if authorized_clients is not None and not Path(authorized_clients).is_dir():
            raise MarisError("authorized_clients folder not found", authorized_clients)
        auth = ThreadAuthenticator(context)
        auth.start()
        auth.configure_curve(domain="*", location=str(authorized_clients) if authorized_clients else zmq.auth.CURVE_ALLOW_ANY)
        return cls(public, secret, auth)

    def secure(self, socket: zmq.Socket) -> None:
        """Make a socket (before bind) a CurveZMQ server."""
        socket.curve_secretkey = self.secret
        socket.curve_publickey = self.public
        socket.curve_server = True

    def stop(self) -> None:
        """Stop the authenticator thread."""
        self.authenticator.stop()


@dataclass(frozen=True)
class ClientCurve:
    """A client's side of CurveZMQ: the server's public key and the client's own key pair."""

    server_public: bytes
    public: bytes
    secret: bytes

    @classmethod
    def load(cls, server_key: str | Path, client_secret: str | Path | None = None) -> ClientCurve:
        """From the server's public key file and, optionally, the client's `.key_secret` (else a fresh pair)."""
        public, secret = load_key_pair(client_secret) if client_secret else zmq.curve_keypair()
        return cls(load_public_key(server_key), public, secret)

    def secure(self, socket: zmq.Socket) -> None:
        """Make a socket (before connect) a CurveZMQ client of this server."""
        socket.curve_serverkey = self.server_public
        socket.curve_publickey = self.public
        socket.curve_secretkey = self.secret
