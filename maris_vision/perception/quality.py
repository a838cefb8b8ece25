"""How well an estimate explains the evidence, and the confidence and covariance the tracker reports.

The quality of a pose is the IoU, in each camera, between the model's silhouette at that pose and
the pixels the evidence calls object (probability > 0.5), both without the arm-masked pixels;
the weaker camera counts. A wrong pose (another blob, a flipped or tilted object) cannot reach a
high IoU in both images at once, which is what makes the confidence mean something.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import rotation_angle
from maris_vision.perception.evidence import EvidenceImage

# Variances reported for directions the data do not constrain at all (a symmetric object's spin):
# a rotation uniform over a full turn, and a metre of translation.
UNCONSTRAINED_ROTATION_VAR = np.pi**2 / 3.0
UNCONSTRAINED_TRANSLATION_VAR = 1.0


def silhouette_iou(silhouette: NDArray[np.uint8], evidence: EvidenceImage) -> float:
    """IoU of the silhouette and the evidence's object pixels over the evidence's ROI, masked pixels excluded."""
    h, w = evidence.probability.shape
    sil = silhouette[evidence.y0 : evidence.y0 + h, evidence.x0 : evidence.x0 + w].astype(bool)
    seen = evidence.masked == 0
    obj = (evidence.probability > 0.5) & seen
    sil &= seen
    union = np.count_nonzero(sil | obj)
    return float(np.count_nonzero(sil & obj) / union) if union else 0.0


def weaker_iou(silhouettes: dict[str, NDArray[np.uint8]], evidence: dict[str, EvidenceImage]) -> float:
    """The pose's quality: the silhouette IoU of the weaker camera (`silhouettes` and `evidence` keyed by camera side)."""
    return min(silhouette_iou(silhouettes[side], evidence[side]) for side in evidence)


# Below this share of the body's extreme points in view (`RoiGeometry.in_view`) a pose gets no confidence; with
# all of them in view, the in-view ramp is 1 (docs/decisions.md: "Confidence when the ends leave the image").
IN_VIEW_LOW = 0.7


def track_quality(cues: dict[str, float]) -> float:
    """A tracked frame's confidence in [0, 1] from its cues (`Tracker`'s `PoseEstimate.cues`): the silhouette
    IoU's ramp times the refinement's stability, the share of the settling ramp done after a lock, the
    decisiveness of the last comparison of hypotheses and the ramp of how much of the body is in view.

    The IoU judges only the part of the outline inside the image: a body whose ends lie outside fits
    its visible part equally well anywhere along its axis, so its own fit cannot vouch for it. (Nor can
    its covariance: an end the lines see but misread pins it as firmly as a right one.)"""
    in_view = ramp(cues["in_view"], IN_VIEW_LOW, 1.0)
    return confidence_from_iou(cues["iou"]) * cues["stability"] * cues["settled"] * cues["decisiveness"] * in_view


def confidence_from_iou(iou: float, low: float = 0.6, high: float = 0.85) -> float:
    """Confidence in [0, 1]: 0 below IoU `low`, 1 above `high`, linear between."""
    return ramp(iou, low, high)


def ramp(value: float, low: float, high: float) -> float:
    """0 below `low`, 1 above `high`, linear between."""
    return float(np.clip((value - low) / (high - low), 0.0, 1.0))


def stability(T_predicted: NDArray[np.float64], T_refined: NDArray[np.float64],
              translation_m: tuple[float, float] = (0.005, 0.02), rotation_deg: tuple[float, float] = (1.0, 4.0)) -> float:  # fmt: skip
    """In [0, 1]: 1 when the refinement moved the prediction less than the first bound, 0 beyond the second.

    The object rests and navigation carries the camera's motion, so a converged track barely moves
    from its prediction; a large correction means the estimate is still settling or jumping between
    fits that explain the outline equally well (depth against tilt, far away).
    """
    moved = float(np.linalg.norm(T_refined[:3, 3] - T_predicted[:3, 3]))
    turned = float(np.degrees(rotation_angle(T_predicted[:3, :3].T @ T_refined[:3, :3])))
    return min(1.0 - ramp(moved, *translation_m), 1.0 - ramp(turned, *rotation_deg))


def position_sigma(covariance: NDArray[np.float64]) -> float:
    """The position's standard deviation (m) along its least constrained direction, from a 6x6 `covariance_cam`."""
    return float(np.sqrt(np.max(np.linalg.eigvalsh(covariance[:3, :3]))))


def spin_free(symmetry_axes: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """3x3 projector that removes rotation about a body's continuous symmetry axes (unit, object frame)."""
    projector = np.eye(3)
    for axis in symmetry_axes:
        projector -= np.outer(axis, axis)
    return projector


def covariance_cam(
    H: NDArray[np.float64], R_cam_obj: NDArray[np.float64], inflation: float, symmetry_axes: list[NDArray[np.float64]] = ()
) -> NDArray[np.float64]:  # fmt: skip
    """6x6 covariance of (x, y, z, rx, ry, rz) in the camera frame from the body-twist information H.

    Position is the object origin's, rotation a small rotation vector about it in camera axes; a
    direction without information gets the unconstrained variances instead of a near-infinite one.
    A continuous symmetry's spin carries no information by definition (what a faceted mesh seems
    to tell about it is an artefact), so it is projected out of H first.
    """
    keep = np.eye(6)
    keep[:3, :3] = spin_free(symmetry_axes)
    prior = np.diag([1.0 / UNCONSTRAINED_ROTATION_VAR] * 3 + [1.0 / UNCONSTRAINED_TRANSLATION_VAR] * 3)
    cov_twist = np.linalg.inv(keep @ H @ keep / inflation + prior)  # (omega, v) in the object frame
    J = np.zeros((6, 6))
    J[:3, 3:] = R_cam_obj  # translation of the origin: R v
    J[3:, :3] = R_cam_obj  # rotation in camera axes: R omega
    cov = J @ cov_twist @ J.T
    return 0.5 * (cov + cov.T)
