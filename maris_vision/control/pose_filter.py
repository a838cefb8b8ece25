"""The object's pose for the controller: vision measurements checked, gated and smoothed in the world frame.

Vision is slower than control and arrives late, with gaps; the object rests, so its world pose is
the quantity to estimate. Each measurement (T_cam_left_obj at its acquisition, with the camera's
navigation pose then) becomes a world pose; it is refused when it is not finite, stale, not
`tracking`, under the confidence threshold, or a jump far from the estimate (a few such jumps in
a row replace the estimate: the object may really be elsewhere). Accepted ones are blended in
with a fixed gain, the orientation after picking the symmetric equivalent nearest the estimate
(the pipe's end-for-end flip and spin must not average into nonsense). Between measurements the
estimate holds; with none for `lost_after_s` the target counts as lost.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from maris_vision.geometry import make_T, rotation_angle
from maris_vision.objects import ObjectModel, symmetry_transforms

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PoseMeasurement:
    """One vision answer: the object in cam_left at `stamp_s`, the camera's world pose then, and the tracker's verdict."""

    stamp_s: float
    T_cam_obj: NDArray[np.float64] | None
    T_world_cam: NDArray[np.float64]
    state: str  # the tracker's, or "unavailable" when the pose source gave no answer
    confidence: float
    reason: str = ""


# Refusals that mean the data or its source is broken (not merely that the tracker has not found the object).
FAULTS = ("non-finite", "stale", "source unavailable")


@dataclass(frozen=True)
class PoseFilterParams:
    """Gates and gains."""

    min_confidence: float = 0.5
    stale_after_s: float = 1.0  # a measurement older than this on arrival is refused
    lost_after_s: float = 3.0  # no accepted measurement for this long: target lost
    gate_m: float = 0.15  # a measurement farther than this from the estimate is a jump...
    jumps_to_reset: int = 3  # ...and this many jumps in a row replace the estimate
    gain: float = 0.3  # share of each accepted measurement blended into the estimate


class PoseFilter:
    """World pose of a resting object from vision measurements."""

    def __init__(self, model: ObjectModel, params: PoseFilterParams = PoseFilterParams()):
        """Prepare the object's symmetries (for choosing among equivalent orientations)."""
        self.params = params
        self._symmetries = [T[:3, :3] for T in symmetry_transforms(model, n_continuous=36)]
        self.T_world_obj: NDArray[np.float64] | None = None
        self.last_accepted_s: float | None = None
        self.accepted = self.refused = 0
        self.last_refusal = ""
        self._jumps = 0

    def update(self, now_s: float, measurement: PoseMeasurement) -> str | None:
        """Take one measurement; the reason it was refused, or None if accepted."""
        reason = self._problem(now_s, measurement)
        if reason is not None:
            self.refused += 1
            self.last_refusal = reason
            return reason
        T = measurement.T_world_cam @ measurement.T_cam_obj
        if self.T_world_obj is not None and np.linalg.norm(T[:3, 3] - self.T_world_obj[:3, 3]) > self.params.gate_m:
            self._jumps += 1
            if self._jumps < self.params.jumps_to_reset:
                self.refused += 1
                self.last_refusal = f"jump of {np.linalg.norm(T[:3, 3] - self.T_world_obj[:3, 3]):.2f} m from the estimate"
                return self.last_refusal
            log.info("object estimate replaced after %d consistent jumps", self._jumps)
            self.T_world_obj = None
        self._jumps = 0
        self.T_world_obj = T if self.T_world_obj is None else self._blend(self.T_world_obj, T)
        self.last_accepted_s = now_s
        self.accepted += 1
        return None

    def lost(self, now_s: float) -> bool:
        """No accepted measurement for `lost_after_s` (or never)."""
        return self.last_accepted_s is None or now_s - self.last_accepted_s > self.params.lost_after_s

    def fault(self, now_s: float) -> str | None:
        """Why the estimate is lost when the cause is broken data or a silent source (not an unseen object), else None."""
        if self.lost(now_s) and self.last_refusal.startswith(FAULTS):
            return self.last_refusal
        return None

    def _problem(self, now_s: float, m: PoseMeasurement) -> str | None:
        if m.state == "unavailable":
            return f"source unavailable: {m.reason}"
        if m.T_cam_obj is None:
            return f"no pose (tracker {m.state})"
        if not (np.all(np.isfinite(m.T_cam_obj)) and np.all(np.isfinite(m.T_world_cam))):
            return "non-finite pose"
        if m.state != "tracking":
            return f"tracker {m.state}"
        if not m.confidence >= self.params.min_confidence:  # also refuses NaN
            return f"confidence {m.confidence:.2f} below {self.params.min_confidence}"
        if now_s - m.stamp_s > self.params.stale_after_s or m.stamp_s > now_s + 1e-6:
            return f"stale or future stamp ({now_s - m.stamp_s:.2f} s old)"
        return None

    def _blend(self, T_est: NDArray[np.float64], T_meas: NDArray[np.float64]) -> NDArray[np.float64]:
        """The estimate moved `gain` of the way to the measurement (orientation: nearest symmetric equivalent)."""
        R_meas = min((T_meas[:3, :3] @ S for S in self._symmetries), key=lambda R: rotation_angle(T_est[:3, :3].T @ R))
        delta = Rotation.from_matrix(T_est[:3, :3].T @ R_meas).as_rotvec()
        R = T_est[:3, :3] @ Rotation.from_rotvec(self.params.gain * delta).as_matrix()
        p = T_est[:3, 3] + self.params.gain * (T_meas[:3, 3] - T_est[:3, 3])
        return make_T(R, p)
