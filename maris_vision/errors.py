"""User-facing errors: one exception type whose message names the file and the problem."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path


class MarisError(Exception):
    """A problem with user input (file, config, name) reported as one clear line by the CLI."""

    def __init__(self, problem: str, path: str | Path | None = None):
        self.path = None if path is None else Path(path)
        self.problem = problem
        super().__init__(f"{path}: {problem}" if path is not None else problem)


def one_line(exc: BaseException) -> str:
    """An exception's message (MuJoCo's and YAML's span several lines) folded into one line."""
    return " ".join(str(exc).split())


def plain_numbers(values: Iterable[float], digits: int = 3) -> str:
    """Numbers as a reader writes them, "(2.000, 0.000, -2.386)": no NumPy repr (`np.float64(...)`) in a message."""
    return "(" + ", ".join(f"{float(v):.{digits}f}" for v in values) + ")"
