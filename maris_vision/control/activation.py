"""Smooth sigmoidal activations of inequality objectives (C1 cosine ramps, exactly 0 and 1 at the ends).

An inequality objective is valid in an interval [lower, upper]; its activation is 0 deeper than
`band` inside the interval and rises to 1 at the boundary and beyond. The ramps are exact zeros
inside, so an objective well within its interval contributes nothing at all to the solution (not
just very little), and C1, so the task-priority solution moves continuously as x crosses the band.
Equality objectives have activation 1. Infinite bounds mean one-sided intervals.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maris_vision.control.linalg import clip


def ramp(u: ArrayLike) -> NDArray[np.float64]:
    """Cosine ramp: 0 for u <= 0, 1 for u >= 1, (1 - cos(pi u)) / 2 in between (C1)."""
    u = clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * u))


def ramp_scalar(u: float) -> float:
    """`ramp` of one number (no array overhead)."""
    return 0.0 if u <= 0.0 else 1.0 if u >= 1.0 else 0.5 * (1.0 - math.cos(math.pi * u))


def activation_above(x: ArrayLike, upper: ArrayLike, band: ArrayLike) -> NDArray[np.float64]:
    """Activation of x <= upper: 0 below upper - band, 1 at upper and above."""
    return ramp((np.asarray(x, dtype=float) - upper) / band + 1.0)


def activation_below(x: ArrayLike, lower: ArrayLike, band: ArrayLike) -> NDArray[np.float64]:
    """Activation of x >= lower: 0 above lower + band, 1 at lower and below."""
    return ramp((lower - np.asarray(x, dtype=float)) / band + 1.0)


def activation_interval(x: ArrayLike, lower: ArrayLike, upper: ArrayLike, band: ArrayLike) -> NDArray[np.float64]:
    """Activation of lower <= x <= upper: the larger of the two one-sided ramps (the ramp is monotone)."""
    x = np.asarray(x, dtype=float)
    return ramp(np.maximum(x - upper, lower - x) / band + 1.0)


def inner_target(x: ArrayLike, lower: ArrayLike, upper: ArrayLike, band: ArrayLike) -> NDArray[np.float64]:
    """Reference x* of an inequality objective: the nearest point of the zero-activation zone."""
    lo = np.asarray(lower, dtype=float) + band
    return np.clip(np.asarray(x, dtype=float), lo, np.maximum(np.asarray(upper, dtype=float) - band, lo))


def equality(m: int) -> NDArray[np.float64]:
    """Activations of an m-row equality objective: all ones."""
    return np.ones(m)
