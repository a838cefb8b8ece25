"""Gauss-Newton on se(3) over whatever modalities it holds, with Tikhonov damping and symmetry handling.

Each iteration draws the body's contour at the current pose in every rectified camera (the
correspondence update, at the iterations the schedule names), asks every modality for its normal
equations at the pose (coarse line spacing first, for capture range, then pixel spacing for
precision), sums them and updates T <- T exp(xi) in the object frame. A body-frame update keeps a
continuous symmetry (the pipe's spin about its axis) on one fixed component of xi, which is damped
hard: that rotation is unobservable, so it must not move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import se3_exp
from maris_vision.perception.body import Body, Contour
from maris_vision.perception.modalities.base import Iteration, Measurements, Modality, NormalEquations


@dataclass(frozen=True)
class Schedule:
    """A refinement's iterations: the line sample spacing of each, the ones that redraw the contour, and its points."""

    steps_px: tuple[float, ...] = (4.0, 2.0, 1.0, 1.0, 1.0)  # one per iteration
    contour_at: tuple[int, ...] = (0, 2)  # iterations that recompute the contour (a few ms each); the first always does
    contour_points: int = 200  # per camera


@dataclass(frozen=True)
class OptimizerParams:
    """Iteration schedule and damping (H is in px^-2 per rad^2 or per m^2)."""

    schedule: Schedule = Schedule()
    # A prior on the pose of the start of the refinement (the prediction), as information per rad^2
    # and per m^2 (1e3 and 1e3: about 2 deg and 3 cm). The data constrain lateral position and the
    # outline's direction far more; the prior matters where they are weak (depth, tilt towards the
    # camera), and there it filters the frame-to-frame jitter (docs/decisions.md: "Prediction prior").
    rotation_damping: float = 1e3
    translation_damping: float = 1e3
    symmetry_damping: float = 1e8
    # Once the lines are sampled at the finest spacing, a step smaller than both of these ends the
    # schedule early: the next would move the pose by about a tenth as much (docs/decisions.md: "Early stop").
    converged_rotation_rad: float = 1e-3
    converged_translation_m: float = 5e-4
    max_rotation_step: float = 0.3  # rad per iteration
    max_translation_step: float = 0.1  # m per iteration
    min_depth_m: float = 0.1  # a step that would bring any of the body nearer the camera than this is not taken


@dataclass
class Refinement:
    """The refined pose, its data-only normal equations, the outline the last correspondences were drawn
    from, how many steps it took, and how far the data would still pull it."""

    T_rect_obj: NDArray[np.float64]
    equations: NormalEquations
    contours: dict[str, Contour]
    iterations: int
    # The twist the data, with the optimizer's own damping but no caller's prior, would still move the
    # refined pose by (linearised at the last iteration). Where a prior held the pose: how hard the data pull.
    data_pull: NDArray[np.float64]

    @property
    def silhouettes(self) -> dict[str, NDArray[np.uint8]]:
        """Each camera's filled silhouette at the pose the last contours were drawn at."""
        return {side: contour.silhouette for side, contour in self.contours.items()}


class Optimizer:
    """Refines a pose of `body` seen by rectified cameras `projections` (side -> 3x4 P) from the evidence of `modalities`."""

    def __init__(self, body: Body, projections: dict[str, NDArray[np.float64]], size: tuple[int, int],
                 modalities: list[Modality], params: OptimizerParams = OptimizerParams()):  # fmt: skip
        self.body, self.projections, self.size = body, projections, size
        self.modalities = list(modalities)
        self.params = params
        damping = np.diag([params.rotation_damping] * 3 + [params.translation_damping] * 3)
        for axis in body.symmetry_axes:
            damping[:3, :3] += params.symmetry_damping * np.outer(axis, axis)
        self.damping = damping

    def refine(self, T_rect_obj: NDArray[np.float64], measurements: Measurements, schedule: Schedule | None = None,
               prior: NDArray[np.float64] | None = None) -> Refinement:  # fmt: skip
        """Run the iteration schedule (or `schedule`) from T_rect_obj on one frame's measurements.

        `prior`: information (6x6, object-frame twist) about the start pose, added to the damping."""
        p = self.params
        damping = self.damping if prior is None else self.damping + prior
        T = np.array(T_rect_obj, dtype=float)
        contours: dict[str, Contour] = {}
        total = NormalEquations.zero()
        moved = np.zeros(6)  # the twist from the start, to first order: what the prior pulls back
        schedule = schedule or p.schedule
        finest = min(schedule.steps_px)
        taken = 0
        last_step = np.zeros(6)  # the step taken from where the last equations were formed
        for i, step in enumerate(schedule.steps_px):
            if i in schedule.contour_at or not contours:
                contours = {side: self.body.contour(T, P, self.size, max_points=schedule.contour_points) for side, P in self.projections.items()}
            iteration = Iteration(step, contours)
            total = NormalEquations.zero()
            for modality in self.modalities:
                total = total + modality.equations(T, measurements, iteration)
            last_step = np.zeros(6)  # these equations are at T: nothing taken from it yet
            if total.count < 6:
                break
            xi = _clamp(np.linalg.solve(total.H + damping, total.g - damping @ moved), p.max_rotation_step, p.max_translation_step)
            T_next = T @ se3_exp(xi)
            if self.too_near_camera(T_next):
                break  # diverging through the camera (a hypothesis far from any fit): projections would be meaningless
            T = T_next
            moved += xi
            last_step = xi
            taken += 1
            if step == finest and np.linalg.norm(xi[:3]) < p.converged_rotation_rad and np.linalg.norm(xi[3:]) < p.converged_translation_m:
                break
        # The equations were formed before the last step: to first order, what they still ask of the refined pose.
        data_pull = np.linalg.solve(total.H + self.damping, total.g) - last_step
        return Refinement(T, total, contours, taken, data_pull)

    def too_near_camera(self, T_rect_obj: NDArray[np.float64]) -> bool:
        """True when part of the body (its bounding box) lies nearer the camera than `min_depth_m`, or behind it."""
        return self.body.nearest_depth(T_rect_obj) < self.params.min_depth_m


def _clamp(xi: NDArray[np.float64], max_rotation: float, max_translation: float) -> NDArray[np.float64]:
    """The twist scaled down so neither its rotation nor its translation exceeds its bound."""
    scale = min(1.0, max_rotation / max(np.linalg.norm(xi[:3]), 1e-12), max_translation / max(np.linalg.norm(xi[3:]), 1e-12))
    return xi * scale
