"""How the bench sections time code, and how fast the machine is just now.

`time_calls` times a loop of calls two ways: calls per second over the whole loop (a rate target's
meaning: whatever happens between the calls counts too) and the median of single calls (robust to
the odd slow one). `one_thread` limits torch and OpenCV to one thread, for figures on one core.
`reference_workload_ms` times a fixed mix of OpenCV, numpy and torch work (run it under
`one_thread`): the machine's speed drifts, so speed figures from different runs compare only
beside it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Timing:
    """A timed loop of calls: calls per second over the loop, and the median seconds of one call."""

    calls_per_s: float
    median_s: float


def time_calls(fn: Callable[[int], object], n: int, first: int = 0) -> Timing:
    """Call `fn(i)` for i = `first` .. `first + n - 1`, timing each call and the whole loop (no warm-up: the caller's)."""
    times = np.empty(n)
    start = time.perf_counter()
    for k in range(n):
        t0 = time.perf_counter()
        fn(first + k)
        times[k] = time.perf_counter() - t0
    total = time.perf_counter() - start
    return Timing(calls_per_s=n / total, median_s=float(np.median(times)))


@contextmanager
def one_thread() -> Iterator[None]:
    """torch and OpenCV limited to one thread inside the block; their thread counts restored after it."""
    import torch

    threads = torch.get_num_threads(), cv2.getNumThreads()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads[0])
        cv2.setNumThreads(threads[1])


def reference_workload_ms(repeats: int = 101) -> float:
    """Median time of a fixed mix of OpenCV, numpy and torch work (run with one thread): the machine's speed just now."""
    import torch

    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    values = rng.random(100_000)
    activations = torch.from_numpy(rng.standard_normal((1, 16, 128, 128), dtype=np.float32))
    kernel = torch.from_numpy(rng.standard_normal((16, 16, 3, 3), dtype=np.float32))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        cv2.GaussianBlur(image, (0, 0), 2.0)
        np.exp(np.log(values + 1.0))
        with torch.inference_mode():
            torch.nn.functional.conv2d(activations, kernel, padding=1)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))
