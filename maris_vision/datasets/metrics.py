"""Pose-estimation metrics, symmetry-aware, with the BOP definitions (Hodaň et al., BOP 2019/2020).

All poses are 4x4 `T_cam_obj` in metres; model points are (N, 3) in the object frame. An object's
symmetries are its discrete symmetry transforms plus at most one continuous axis, handled exactly
where it is cheap (rotation error: closed-form minimum over the axis angle) and discretised where
BOP discretises too (MSSD, MSPD).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from maris_vision.geometry import make_T, rotation_about_axis, rotation_angle, transform_points
from maris_vision.objects.model import ObjectModel, symmetry_transforms

# Success criteria of the issue: RBOT's 5 cm / 5 deg, grasp-ready 10 mm / 5 deg, ADD(-S) < 0.1 d.
RBOT_T_M, RBOT_R_DEG = 0.05, 5.0
GRASP_T_M, GRASP_R_DEG = 0.010, 5.0
ADD_FRACTION = 0.1
WRONG_ERROR_M = 0.05  # a pose farther than this from the truth is wrong (records.FrameRecord.confident_wrong, wrong_while_tracking_rate)


@dataclass(frozen=True)
class Symmetry:
    """An object's symmetries: discrete transforms (identity first) and an optional continuous axis."""

    discrete: tuple[NDArray[np.float64], ...]
    axis: NDArray[np.float64] | None = None
    offset: NDArray[np.float64] | None = None
    discretised: tuple[NDArray[np.float64], ...] = ()  # every transform, continuous axis in steps

    @classmethod
    def of(cls, model: ObjectModel, continuous_steps: int = 360) -> Symmetry:
        """The symmetries recorded for an object (at most one continuous axis, as BOP objects have)."""
        if len(model.symmetries_continuous) > 1:
            raise ValueError(f"{model.name}: more than one continuous symmetry axis is not supported")
        discrete = (np.eye(4), *(np.asarray(T, dtype=float) for T in model.symmetries_discrete))
        axis = offset = None
        if model.symmetries_continuous:
            sym = model.symmetries_continuous[0]
            axis = np.asarray(sym.axis, dtype=float) / np.linalg.norm(sym.axis)
            offset = np.asarray(sym.offset, dtype=float)
        return cls(discrete, axis, offset, tuple(symmetry_transforms(model, continuous_steps)))

    @property
    def is_symmetric(self) -> bool:
        """Whether any transform but the identity leaves the object unchanged."""
        return len(self.discrete) > 1 or self.axis is not None


# An object without symmetries: only the identity.
NO_SYMMETRY = Symmetry((np.eye(4),), discretised=(np.eye(4),))


def _about_axis(axis: NDArray[np.float64], offset: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    R = rotation_about_axis(axis, angle)
    return make_T(R, offset - R @ offset)


def _best_axis_angle(R_rel: NDArray[np.float64], axis: NDArray[np.float64]) -> float:
    """The angle theta about `axis` minimising the rotation angle of Rot(axis, theta)^T R_rel (closed form).

    In a frame Q whose z is the axis, trace(Rz(theta)^T M) = M22 + (M00 + M11) cos + (M10 - M01) sin.
    """
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    Q = np.column_stack([x, np.cross(axis, x), axis])
    M = Q.T @ R_rel @ Q
    return float(np.arctan2(M[1, 0] - M[0, 1], M[0, 0] + M[1, 1]))


def pose_error(T_est: NDArray, T_gt: NDArray, symmetry: Symmetry = NO_SYMMETRY) -> tuple[float, float]:
    """(rotation error in degrees, translation error in metres), minimised over the object's symmetries."""
    best = (np.inf, np.inf)
    for S in symmetry.discrete:
        T_sym = T_gt @ S
        if symmetry.axis is not None:
            theta = _best_axis_angle(T_sym[:3, :3].T @ T_est[:3, :3], symmetry.axis)
            T_sym = T_sym @ _about_axis(symmetry.axis, symmetry.offset, theta)
        rot = np.degrees(rotation_angle(T_sym[:3, :3].T @ T_est[:3, :3]))
        trans = float(np.linalg.norm(T_est[:3, 3] - T_sym[:3, 3]))
        best = min(best, (float(rot), trans))
    return best


def add(T_est: NDArray, T_gt: NDArray, points: NDArray) -> float:
    """ADD: mean distance between model points under the two poses (Hinterstoisser et al. 2012)."""
    return float(np.linalg.norm(transform_points(T_est, points) - transform_points(T_gt, points), axis=1).mean())


def add_s(T_est: NDArray, T_gt: NDArray, points: NDArray) -> float:
    """ADD-S: mean distance from each estimated model point to the closest ground-truth model point."""
    distances, _ = cKDTree(transform_points(T_gt, points)).query(transform_points(T_est, points))
    return float(np.mean(distances))


# The symmetry search first bounds every transform's maximum distance from below on a subset of the
# points, then measures all points only for the transforms whose bound can still beat the best so far:
# the same minimum as measuring every transform on every point, at a fraction of the work.
_BOUND_POINTS = 64
_SYMMETRY_BATCH = 16


def _min_max_distance(T_est: NDArray, T_gt: NDArray, points: NDArray, symmetry: Symmetry, K: NDArray | None = None) -> float:
    """min over the discretised symmetries S of max over the points of |x_est - x_gt(S)|, in 3-D or, given K, in pixels."""
    points = np.asarray(points, dtype=float)
    transforms = np.asarray(T_gt, dtype=float) @ np.asarray(symmetry.discretised, dtype=float)

    def image(p: NDArray) -> NDArray:
        if K is None:
            return p
        uvw = p @ np.asarray(K, dtype=float).T
        return uvw[..., :2] / uvw[..., 2:3]

    def max_distances(T: NDArray, subset: slice) -> NDArray:
        p = points[subset]
        x_gt = image(p @ T[:, :3, :3].transpose(0, 2, 1) + T[:, None, :3, 3])
        return np.linalg.norm(x_est[subset] - x_gt, axis=-1).max(axis=1)

    x_est = image(transform_points(T_est, points))
    bounds = max_distances(transforms, slice(None, None, max(1, len(points) // _BOUND_POINTS)))
    order = np.argsort(bounds, kind="stable")
    best = np.inf
    for start in range(0, len(order), _SYMMETRY_BATCH):
        batch = order[start : start + _SYMMETRY_BATCH]
        if bounds[batch[0]] >= best:
            break
        best = min(best, float(max_distances(transforms[batch], slice(None)).min()))
    return best


def mssd(T_est: NDArray, T_gt: NDArray, points: NDArray, symmetry: Symmetry = NO_SYMMETRY) -> float:
    """MSSD (BOP): maximum symmetry-aware surface distance, minimised over the symmetry transforms."""
    return _min_max_distance(T_est, T_gt, points, symmetry)


def mspd(T_est: NDArray, T_gt: NDArray, points: NDArray, K: NDArray, symmetry: Symmetry = NO_SYMMETRY) -> float:
    """MSPD (BOP): maximum symmetry-aware projection distance in pixels, minimised over the symmetries."""
    return _min_max_distance(T_est, T_gt, points, symmetry, K)


@dataclass(frozen=True)
class FrameErrors:
    """Every per-frame error of one estimate against the ground truth."""

    rotation_deg: float
    translation_m: float
    add_m: float
    add_s_m: float
    mssd_m: float
    mspd_px: float
    diameter_m: float
    symmetric: bool

    @property
    def add_or_add_s_m(self) -> float:
        """ADD for an object without symmetries, ADD-S for a symmetric one (the usual ADD(-S))."""
        return self.add_s_m if self.symmetric else self.add_m

    @property
    def rbot_success(self) -> bool:
        """Within 5 cm and 5 degrees (RBOT)."""
        return self.translation_m <= RBOT_T_M and self.rotation_deg <= RBOT_R_DEG

    @property
    def grasp_ready(self) -> bool:
        """Within 10 mm and 5 degrees: good enough to close the gripper on."""
        return self.translation_m <= GRASP_T_M and self.rotation_deg <= GRASP_R_DEG

    @property
    def add_success(self) -> bool:
        """ADD(-S) below a tenth of the object's diameter."""
        return self.add_or_add_s_m < ADD_FRACTION * self.diameter_m


def frame_errors(
    T_est: NDArray, T_gt: NDArray, points: NDArray, K: NDArray, diameter_m: float, symmetry: Symmetry = NO_SYMMETRY
) -> FrameErrors:
    """All errors of one estimate (left camera pose, model points in the object frame)."""
    rotation_deg, translation_m = pose_error(T_est, T_gt, symmetry)
    return FrameErrors(
        rotation_deg=rotation_deg,
        translation_m=translation_m,
        add_m=add(T_est, T_gt, points),
        add_s_m=add_s(T_est, T_gt, points),
        mssd_m=mssd(T_est, T_gt, points, symmetry),
        mspd_px=mspd(T_est, T_gt, points, K, symmetry),
        diameter_m=diameter_m,
        symmetric=symmetry.is_symmetric,
    )


def accuracy_curve(errors: Sequence[float], max_threshold: float, steps: int = 100) -> tuple[NDArray, NDArray]:
    """(thresholds, fraction of errors at or below each): the curve under which AUC is measured."""
    thresholds = np.linspace(0.0, max_threshold, steps + 1)
    e = np.asarray(errors, dtype=float)
    if e.size == 0:
        return thresholds, np.zeros_like(thresholds)
    return thresholds, (e[None, :] <= thresholds[:, None]).mean(axis=1)


def auc(errors: Sequence[float], max_threshold: float, steps: int = 1000) -> float:
    """Area under the accuracy-threshold curve up to `max_threshold`, normalised to [0, 1]."""
    thresholds, accuracy = accuracy_curve(errors, max_threshold, steps)
    return float(np.trapezoid(accuracy, thresholds) / max_threshold)


@dataclass(frozen=True)
class TrackedFrame:
    """One frame of a sequence as the tracker reported it, with its error against the ground truth."""

    time_s: float
    state: str  # "searching", "tracking" or "lost"
    translation_m: float  # inf where the method gave no estimate


@dataclass(frozen=True)
class SequenceFigures:
    """Initialisation and honesty figures of one sequence."""

    initialised: bool  # reached a correct lock (tracking, error <= 5 cm) at some frame
    time_to_first_lock_s: float  # from the first frame; inf if never
    wrong_while_tracking_frames: int  # tracking but error > 5 cm
    tracking_frames: int


def sequence_figures(frames: Sequence[TrackedFrame]) -> SequenceFigures:
    """Initialisation success, time to first correct lock and the frames wrong while tracking of a sequence."""
    if not frames:
        return SequenceFigures(False, np.inf, 0, 0)
    start = frames[0].time_s
    locked = [f.time_s - start for f in frames if f.state == "tracking" and f.translation_m <= WRONG_ERROR_M]
    tracking = [f for f in frames if f.state == "tracking"]
    wrong = sum(1 for f in tracking if not f.translation_m <= WRONG_ERROR_M)
    return SequenceFigures(bool(locked), locked[0] if locked else np.inf, wrong, len(tracking))


def wrong_while_tracking_rate(sequences: Iterable[SequenceFigures]) -> float:
    """Fraction of the frames reported as tracking whose error exceeds 5 cm (0 when none tracked).

    Not "confident but wrong", which judges the confidence a client acts on, over every frame
    (records.FrameRecord.confident_wrong); this one judges the state alone, over the tracked frames."""
    figures = list(sequences)
    tracked = sum(s.tracking_frames for s in figures)
    return sum(s.wrong_while_tracking_frames for s in figures) / tracked if tracked else 0.0


def band(value: float, edges: Sequence[float]) -> str:
    """The label '[lo, hi)' of the band of `edges` a value falls in; the last band is open-ended."""
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        if lo <= value < hi:
            return f"[{lo:g}, {hi:g})"
    return f">= {edges[-1]:g}" if value >= edges[-1] else f"< {edges[0]:g}"


def breakdown(items: Iterable, key: Callable[[object], str], figure: Callable[[list], float]) -> dict[str, float]:
    """A figure computed per group of items, groups by `key` (water class, distance band, ...), sorted."""
    groups: dict[str, list] = {}
    for item in items:
        groups.setdefault(key(item), []).append(item)
    return {name: figure(groups[name]) for name in sorted(groups)}
