"""What every modality hands the optimizer: normal equations in the body twist (omega, v) of the object frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass
class NormalEquations:
    """H = sum w J^T J and g = sum w J r for the update T <- T exp(xi); `count` residuals went in."""

    H: NDArray[np.float64]
    g: NDArray[np.float64]
    count: int

    @classmethod
    def zero(cls) -> NormalEquations:
        """Equations with no evidence."""
        return cls(np.zeros((6, 6)), np.zeros(6), 0)

    @classmethod
    def from_rows(cls, J: NDArray[np.float64], r: NDArray[np.float64], w: NDArray[np.float64]) -> NormalEquations:
        """Equations from Jacobian rows J (N,6), residuals r (N,) and weights w (N,)."""
        Jw = J * w[:, None]
        return cls(Jw.T @ J, Jw.T @ r, len(r))

    def __add__(self, other: NormalEquations) -> NormalEquations:
        return NormalEquations(self.H + other.H, self.g + other.g, self.count + other.count)


def twist_rows(points_obj: NDArray[np.float64], directions_obj: NDArray[np.float64]) -> NDArray[np.float64]:
    """Jacobian rows d(a . X)/d xi of X = R p + t under T <- T exp(xi), with a = R a_obj: rows [p x a_obj, a_obj]."""
    p, a = points_obj, directions_obj
    rows = np.empty((len(p), 6))
    # p x a by components: np.cross costs more in its axis handling than in the products on these short arrays.
    rows[:, 0] = p[:, 1] * a[:, 2] - p[:, 2] * a[:, 1]
    rows[:, 1] = p[:, 2] * a[:, 0] - p[:, 0] * a[:, 2]
    rows[:, 2] = p[:, 0] * a[:, 1] - p[:, 1] * a[:, 0]
    rows[:, 3:] = a
    return rows
