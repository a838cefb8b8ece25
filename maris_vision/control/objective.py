"""The control objective: a variable x with its Jacobian w.r.t. ẏ, a reactive reference rate and an activation.

Following the seed (Simetti & Casalino's task-priority framework), each objective gives, at every
control tick, the current value x, the Jacobian J (m x Y_DIM, ẋ = J ẏ), a reference rate
ẋ̄ = −γ (x − x*) saturated to a maximum rate, and per-row activations a ∈ [0, 1]. Inequality
objectives take x* as the nearest point of their zero-activation zone; equality objectives are
always active.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.activation import (
    activation_interval,
    equality,
    inner_target,
    ramp_scalar,
)
from maris_vision.control.state import ControlState
from maris_vision.control.system import Y_DIM


@dataclass
class ObjectiveTerms:
    """One objective's contribution at a tick: x (m), J (m x Y_DIM), reference rate (m), activation (m)."""

    x: NDArray[np.float64]
    J: NDArray[np.float64]
    xdot_ref: NDArray[np.float64]
    activation: NDArray[np.float64]

    @classmethod
    def inactive(cls, m: int) -> ObjectiveTerms:
        """Terms of an objective that cannot be evaluated now (e.g. no object estimate): zero activation."""
        return cls(np.zeros(m), np.zeros((m, Y_DIM)), np.zeros(m), np.zeros(m))


def reference_rate(x: NDArray[np.float64], x_star: NDArray[np.float64], gain: float, max_rate: float) -> NDArray[np.float64]:
    """ẋ̄ = −γ (x − x*), scaled down as a whole (direction kept) so its norm is at most max_rate."""
    rate = -gain * (np.asarray(x, dtype=float) - x_star)
    norm = float(np.linalg.norm(rate))
    return rate * (max_rate / norm) if norm > max_rate else rate


class Objective(ABC):
    """A control objective; subclasses implement `compute`. `dim` is the number of rows."""

    name: str
    dim: int

    @abstractmethod
    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x, J, reference rate and activation at this state."""

    def on_enter(self, state: ControlState) -> None:
        """Hook called when an action that uses this objective becomes current (e.g. to latch a target)."""

    def on_tick(self, state: ControlState) -> None:
        """Hook called once at the end of every tick that computed this objective (e.g. to advance a clock).

        `compute` is a pure function of the state, so evaluating the objectives changes nothing; what
        an objective keeps from tick to tick advances here.
        """

    @property
    def is_rate(self) -> bool:
        """True for objectives whose x is a velocity (x = J ẏ), not a function of the configuration."""
        return False


class InequalityObjective(Objective):
    """An objective valid in [lower, upper], active only within `band` of the boundary and beyond."""

    def __init__(self, name: str, lower: float, upper: float, band: float, gain: float, max_rate: float) -> None:
        self.name, self.lower, self.upper, self.band = name, lower, upper, band
        self.gain, self.max_rate = gain, max_rate
        self._scalar_bounds = np.ndim(lower) == 0

    def terms(self, x: NDArray[np.float64], J: NDArray[np.float64]) -> ObjectiveTerms:
        """Complete x and J with the inner-target reference rate and the interval activation."""
        if self._scalar_bounds and x.shape == (1,):
            return self._scalar_terms(float(x[0]), J)
        x_star = inner_target(x, self.lower, self.upper, self.band)
        return ObjectiveTerms(
            x, J, reference_rate(x, x_star, self.gain, self.max_rate), activation_interval(x, self.lower, self.upper, self.band)
        )

    def _scalar_terms(self, x: float, J: NDArray[np.float64]) -> ObjectiveTerms:
        # Same as the array path for one row, in plain floats: most inequality objectives are scalars
        # and NumPy's per-call overhead would dominate the control tick.
        lo, hi, band = self.lower, self.upper, self.band
        a = ramp_scalar(max(x - hi, lo - x) / band + 1.0)
        x_star = min(max(x, lo + band), max(hi - band, lo + band))
        rate = max(-self.max_rate, min(self.max_rate, -self.gain * (x - x_star)))
        return ObjectiveTerms(np.array([x]), J, np.array([rate]), np.array([a]))


class MotionMinimality(Objective):
    """x = one part of ẏ (a rate objective), J selects it, ẋ̄ = 0: that part of the system kept still."""

    def __init__(self, name: str, part: slice) -> None:
        self.name = name
        self.dim = part.stop - part.start
        self._J = np.zeros((self.dim, Y_DIM))
        self._J[:, part] = np.eye(self.dim)

    @property
    def is_rate(self) -> bool:
        """x is a velocity."""
        return True

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """Selection Jacobian and zero reference (x is not a configuration function: reported as zeros)."""
        return ObjectiveTerms(np.zeros(self.dim), self._J, np.zeros(self.dim), equality(self.dim))
