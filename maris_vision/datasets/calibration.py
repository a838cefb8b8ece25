"""Is the confidence a probability? The reliability diagram and expected calibration error of a method's answers.

Which frames count: every frame. A frame without a pose counts with confidence 0 (a client that
receives nothing has nothing to act on) and as not correct; a frame is correct when its estimate
is within 5 cm / 5 deg of the truth. Confidences fall into equal-width bins over [0, 1] (the last
bin includes 1); the expected calibration error is the bin-count-weighted mean of |share correct -
mean confidence| over the bins (Guo et al. 2017, "On calibration of modern neural networks").
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import msgspec
import numpy as np

BINS = 10
DEFINITION = (
    "Every frame counts: a frame without a pose counts with confidence 0 and as wrong; a frame is right when its estimate is "
    "within 5 cm / 5 deg. Confidences fall into 10 equal-width bins over [0, 1] (the last includes 1); the expected calibration "
    "error (ECE) is the bin-count-weighted mean of |share right - mean confidence|."
)


class ReliabilityBin(msgspec.Struct, frozen=True):
    """One confidence bin: its edges, how many frames fell in it, their mean confidence and the share right."""

    low: float
    high: float
    frames: int
    mean_confidence: float
    accuracy: float


class Reliability(msgspec.Struct, frozen=True):
    """A reliability diagram and its expected calibration error (nan when there are no frames)."""

    bins: list[ReliabilityBin]
    frames: int
    ece: float


def reliability(confidences: Sequence[float], correct: Sequence[bool], bins: int = BINS) -> Reliability:
    """The reliability diagram of answers with these confidences (in [0, 1]) and correctness."""
    c = np.asarray(confidences, dtype=float)
    ok = np.asarray(correct, dtype=bool)
    if c.shape != ok.shape:
        raise ValueError(f"{c.size} confidences but {ok.size} correctness flags")
    if c.size and (np.nanmin(c) < 0 or np.nanmax(c) > 1 or np.isnan(c).any()):
        raise ValueError("confidences must lie in [0, 1]")
    edges = np.linspace(0.0, 1.0, bins + 1)
    index = np.clip(np.searchsorted(edges, c, side="right") - 1, 0, bins - 1)
    table, gap = [], 0.0
    for b in range(bins):
        inside = index == b
        n = int(inside.sum())
        mean_c = float(c[inside].mean()) if n else math.nan
        acc = float(ok[inside].mean()) if n else math.nan
        table.append(ReliabilityBin(float(edges[b]), float(edges[b + 1]), n, mean_c, acc))
        if n:
            gap += n * abs(acc - mean_c)
    return Reliability(table, int(c.size), gap / c.size if c.size else math.nan)
