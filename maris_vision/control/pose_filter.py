"""The object's pose for the controller: vision measurements checked, gated and smoothed in the world frame.

Vision is slower than control and arrives late, with gaps; the object rests, so its world pose is
the quantity to estimate. Each measurement (T_cam_left_obj at its acquisition, with the camera's
navigation pose then) becomes a world pose; it is refused when it is not finite, stale, not
`tracking` (a `held` pose moves with the hand: not a resting object's), under the confidence threshold, or a jump far from the estimate. Several jumps in a
row that agree with the first of them replace the estimate (the object may really be elsewhere); jumps
that scatter are a tracker locking onto the wrong thing and do not. Accepted ones are blended in,
the orientation after picking the symmetric equivalent nearest the estimate (the pipe's
end-for-end flip and spin must not average into nonsense). Between measurements the estimate
holds; with none for `lost_after_s` the target counts as lost.

Once many measurements have confirmed the estimate it is held more firmly, because the object
rests: a tracker that slides off it (onto a patch of seabed the network takes for the object, in
turbid water) moves while the object does not. A confirmed estimate blends with a smaller gain
inside a tighter gate, is replaced only by a long run of agreeing jumps, and outlasts a long gap
(the hand hides the object while it comes down over it).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from maris_vision.estimate import UNAVAILABLE, PoseEstimate
from maris_vision.geometry import make_T, rotation_angle
from maris_vision.objects.model import ObjectModel, symmetry_transforms

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PoseMeasurement:
    """One vision answer: the tracker's estimate of the frame acquired at `stamp_s`, and the camera's world pose then."""

    stamp_s: float
    T_world_cam: NDArray[np.float64]
    estimate: PoseEstimate  # state UNAVAILABLE when the pose source gave no answer


# Refusals that mean the data or its source is broken (not merely that the tracker has not found the object).
FAULTS = ("non-finite", "stale", "source unavailable")


@dataclass(frozen=True)
class PoseFilterParams:
    """Gates and gains."""

    min_confidence: float = 0.5
    stale_after_s: float = 1.0  # a measurement older than this on arrival is refused
    lost_after_s: float = 3.0  # no accepted measurement for this long: target lost
    gate_m: float = 0.15  # a measurement farther than this from the estimate is a jump...
    jumps_to_reset: int = 5  # ...and this many jumps in a row that agree replace it:
    jump_agreement_m: float = 0.05  # each within this of the run's first (a sliding track keeps restarting the run)
    gain: float = 0.3  # share of each accepted measurement blended into the estimate
    # A confirmed estimate (this many accepted measurements since it started):
    confirmed_after: int = 20
    confirmed_gate_m: float = 0.06
    confirmed_jumps_to_reset: int = 30  # 3 s of agreeing jumps at the camera's 10 Hz
    confirmed_gain: float = 0.05  # a track sliding faster than gate x gain (3 mm per frame) falls behind and out of the gate
    confirmed_lost_after_s: float = 30.0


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
        self._first_jump: NDArray[np.float64] | None = None
        self._support = 0  # accepted measurements since the estimate was (re)started

    def update(self, now_s: float, measurement: PoseMeasurement) -> str | None:
        """Take one measurement; the reason it was refused, or None if accepted."""
        reason = self._problem(now_s, measurement)
        if reason is not None:
            self.refused += 1
            self.last_refusal = reason
            return reason
        T = measurement.T_world_cam @ measurement.estimate.T_cam_left_obj
        p, confirmed = self.params, self.confirmed
        gate, jumps_to_reset = (p.confirmed_gate_m, p.confirmed_jumps_to_reset) if confirmed else (p.gate_m, p.jumps_to_reset)
        distance = None if self.T_world_obj is None else float(np.linalg.norm(T[:3, 3] - self.T_world_obj[:3, 3]))
        if distance is not None and distance > gate:
            agrees = self._first_jump is not None and np.linalg.norm(T[:3, 3] - self._first_jump) <= p.jump_agreement_m
            if not agrees:
                self._jumps, self._first_jump = 0, T[:3, 3].copy()
            self._jumps += 1
            if self._jumps < jumps_to_reset:
                self.refused += 1
                self.last_refusal = f"jump of {distance:.2f} m from the estimate"
                return self.last_refusal
            log.info("object estimate replaced after %d consistent jumps", self._jumps)
            self.T_world_obj, self._support = None, 0
        self._jumps, self._first_jump = 0, None
        self.T_world_obj = T if self.T_world_obj is None else self._blend(self.T_world_obj, T, p.confirmed_gain if confirmed else p.gain)
        self.last_accepted_s = now_s
        self.accepted += 1
        self._support += 1
        return None

    @property
    def confirmed(self) -> bool:
        """The estimate is backed by `confirmed_after` accepted measurements."""
        return self._support >= self.params.confirmed_after

    def lost(self, now_s: float) -> bool:
        """No accepted measurement for `lost_after_s` (`confirmed_lost_after_s` once confirmed), or never one."""
        timeout = self.params.confirmed_lost_after_s if self.confirmed else self.params.lost_after_s
        return self.last_accepted_s is None or now_s - self.last_accepted_s > timeout

    def fault(self, now_s: float) -> str | None:
        """Why no good measurement came for `lost_after_s` when the cause is broken data or a silent source, else None.

        A confirmed estimate outlasts an unseen object, not a broken source: that stops the approach after the short timeout.
        """
        silent = self.last_accepted_s is None or now_s - self.last_accepted_s > self.params.lost_after_s
        if silent and self.last_refusal.startswith(FAULTS):
            return self.last_refusal
        return None

    def _problem(self, now_s: float, m: PoseMeasurement) -> str | None:
        e = m.estimate
        if e.state == UNAVAILABLE:
            return f"source unavailable: {e.reason}"
        if e.T_cam_left_obj is None:
            return f"no pose (tracker {e.state})"
        if not (np.all(np.isfinite(e.T_cam_left_obj)) and np.all(np.isfinite(m.T_world_cam))):
            return "non-finite pose"
        if e.state != "tracking":
            return f"tracker {e.state}"
        if not e.confidence >= self.params.min_confidence:  # also refuses NaN
            return f"confidence {e.confidence:.2f} below {self.params.min_confidence}"
        if now_s - m.stamp_s > self.params.stale_after_s or m.stamp_s > now_s + 1e-6:
            return f"stale or future stamp ({now_s - m.stamp_s:.2f} s old)"
        return None

    def _blend(self, T_est: NDArray[np.float64], T_meas: NDArray[np.float64], gain: float) -> NDArray[np.float64]:
        """The estimate moved `gain` of the way to the measurement (orientation: nearest symmetric equivalent)."""
        R_meas = min((T_meas[:3, :3] @ S for S in self._symmetries), key=lambda R: rotation_angle(T_est[:3, :3].T @ R))
        delta = Rotation.from_matrix(T_est[:3, :3].T @ R_meas).as_rotvec()
        R = T_est[:3, :3] @ Rotation.from_rotvec(gain * delta).as_matrix()
        p = T_est[:3, 3] + gain * (T_meas[:3, 3] - T_est[:3, 3])
        return make_T(R, p)
