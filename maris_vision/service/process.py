"""`maris serve` as a child process on loopback: started, waited for, measured, stopped.

`ServiceProcess` starts the real command and waits for its ready line; `free_ports` picks the
three ports a service started next will bind, and `write_config` writes the config file that names
them. The closed loop's `service` pose source, the load benchmark and the service tests use them.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import msgspec
import psutil
import yaml

from maris_vision.errors import MarisError
from maris_vision.service.config import Ports

START_TIMEOUT_S = 180  # seconds to wait for the ready line


class ServiceProcess:
    """`maris serve --config FILE` as a child process (SIGINT on close)."""

    def __init__(self, config_path: str | Path, *args: str, threads: int | None = None):
        """Start it and wait for the ready line; MarisError with its stderr if it does not come."""
        env = os.environ | ({"OMP_NUM_THREADS": str(threads)} if threads else {})
        command = [sys.executable, "-m", "maris_vision.cli", "serve", "--config", str(config_path), *args]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.stderr_lines: list[str] = []
        threading.Thread(target=self._read_stderr, daemon=True).start()
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(self.process.stdout.readline()), daemon=True)
        reader.start()
        reader.join(START_TIMEOUT_S)
        if not line or not line[0].startswith("maris serve ready"):
            self.process.kill()
            raise MarisError(f"maris serve did not start: {''.join(self.stderr_lines[-20:])}")
        self.psutil = psutil.Process(self.process.pid)

    def _read_stderr(self) -> None:
        for text in self.process.stderr:
            self.stderr_lines.append(text)

    def rss_bytes(self) -> int:
        """The service's resident memory now."""
        return self.psutil.memory_info().rss

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 30.0) -> int:
        """Signal it and wait; its exit code. One that does not stop dumps its threads' stacks, is killed, and is an error."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
        try:
            return self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGUSR1)  # `maris serve` dumps every thread's stack (faulthandler)
            time.sleep(1.0)
            self.process.kill()
            self.process.wait()
            raise MarisError(f"maris serve did not stop within {timeout_s:.0f} s of signal {sig}; its last output: "
                             f"{''.join(self.stderr_lines[-60:])}") from None  # fmt: skip


def free_ports() -> Ports:
    """Three TCP ports free on loopback now (for a service started next)."""
    sockets = [socket.socket() for _ in range(3)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    numbers = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return Ports(frames=numbers[0], poses=numbers[1], control=numbers[2])


def write_config(path: Path, ports: Ports, **keys) -> Path:
    """A service config file with these ports and other keys."""
    path.write_text(yaml.safe_dump({"ports": msgspec.to_builtins(ports)} | keys))
    return path
