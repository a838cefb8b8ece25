"""The modality interface: every source of evidence about the pose hands the optimizer normal equations.

As in M3T (DLR's 3DObjectTracking), a modality turns one frame's measurements into the gradient and
Hessian of its cost at the current pose, in the body twist (omega, v) of the object frame; the
optimizer sums whatever modalities it holds and takes the Gauss-Newton step.

What a modality may read is fixed here: the frame's `Measurements` (each camera's evidence image, the
left ROI's disparity) and the iteration's `Iteration` (the line spacing, the body's outline in each
camera, which the optimizer draws once for all of them). A modality that needs another kind of data
(edges, a second stereo pair) adds a field to `Measurements` and has the tracker's frame view
(`view.py`) fill it; the optimizer does not change.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.body import Contour
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.roi_stereo import DisparityImage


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


@dataclass(frozen=True)
class Measurements:
    """One frame's data the modalities read: each rectified camera's object evidence, and the stereo when it ran."""

    evidence: dict[str, EvidenceImage]  # side -> evidence of that camera's region of interest
    disparity: DisparityImage | None = None  # the left ROI's disparity; None: no stereo this time


@dataclass(frozen=True)
class Iteration:
    """What one Gauss-Newton iteration shares with every modality."""

    step_px: float  # sample spacing of the correspondence lines (coarse first, for capture range)
    contours: dict[str, Contour]  # side -> the body's outline, drawn at the pose of the last correspondence update


class Modality(ABC):
    """One kind of evidence about the object's pose."""

    @abstractmethod
    def equations(self, T_rect_obj: NDArray[np.float64], measurements: Measurements, iteration: Iteration) -> NormalEquations:
        """The normal equations of this modality's residuals at the pose (rectified left frame); zero ones when it has no data."""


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
