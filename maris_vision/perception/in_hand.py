"""The object in the hand: once the gripper has closed on it, the object moves with the hand.

While the fingers are open the object rests, and the tracker predicts it from the camera's motion.
The robot state says when that stops: the finger encoders. The grip begins when every finger's
proximal joint has closed at least `closing_travel_rad` from the most open angle seen since the
fingers were last open, and the fingers have stopped (no finger joint moved more than
`settled_rad` since the previous frame), with the tracked object between them (its surface within
`reach_m` of the hand's `grasp` frame) at that first frame of the closed hand: an estimate made later
may already have been dragged along by the hand, so it never starts a grip. A hand seen only ever closed (a dataset's fixed posture)
never begins a grip. At that frame the grasp offset T_grasp_obj is recorded from the tracker's
estimate and the hand's pose in the camera frame, which the kinematics give exactly: the cameras
and the arm ride on the same vehicle, so the arm's joint angles place the hand in the camera frame
and navigation plays no part.

While the grip lasts, each frame's prediction is the hand's pose times that offset. The refinement
reads only what shows between the fingers (the arm mask already removes arm and finger pixels), held
to the prediction by a prior. The state is `held`: the pose comes from the hand. The confidence says
how much of the object was seen and how well the data agreed with the hand: where the data alone
would take the pose (the refinement's data pull, which the prior does not hide) against the
prediction, within `agree_m`, `agree_deg` (a firm grip barely moves the object: tighter than a
resting track's); with too little visible to check the prediction it is 0 and the reason says so.
A hand that has closed without a grip (the tracked pose was not between the fingers) may hold the
object all the same, where the tracker cannot place it: until it opens, `doubted` says so, and the
tracker reports no confidence in its resting estimate. The object can slip in the grip, so the offset follows the
refined pose by `follow_gain` per frame, but only from a complete view: most of the silhouette
visible and none of it cut by the image border (an outline the border cuts pulls a body along its
axis, docs/decisions.md: "Orientation memory"), so a biased view never becomes the hand's belief.
Never a resting pose: the grip ends, and the tracker returns to tracking from the last held pose,
when the fingers open (the mean proximal angle `release_travel_rad` below the grip's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from maris_vision.geometry import invert_T, make_T, se3_exp, transform_points
from maris_vision.perception.body import Body
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.optimizer import Refinement
from maris_vision.perception.quality import confidence_from_iou, ramp, stability, weaker_iou
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import FINGER_JOINTS, UVMSModel

PROXIMALS = tuple(j for j in FINGER_JOINTS if j.endswith("_j1"))
HAND_FRAME = "grasp"  # the robot model's site where a power-grasped cylinder's axis sits


@dataclass(frozen=True)
class InHandParams:
    """When the hand holds the object, how firmly the prediction holds, and how much must be seen to trust it."""

    closing_travel_rad: float = 0.3  # every proximal this far closed from its most open angle: the hand has closed
    release_travel_rad: float = 0.15  # the proximals' mean this far open of the grip's: the hand has let go
    settled_rad: float = 0.03  # no finger joint moved more than this since the last frame (closing runs at 0.15): the fingers have stopped
    reach_m: float = 0.1  # the object's surface within this of the grasp frame: it is between the fingers (28 cm long)
    # Information of the hand's prediction, added to the optimizer's damping (rotation per rad^2, translation
    # per m^2; the optimizer's own 1e3 is about 2 deg and 3 cm): the grip holds the object, the view between
    # the fingers is partial.
    prior_rotation: float = 1e4
    prior_translation: float = 1e4
    accept_iou: float = 0.6  # the visible parts' silhouette IoU, in the weaker camera, at which the evidence is believed
    agree_m: tuple[float, float] = (0.003, 0.010)  # the refinement moved the prediction less than the first: full confidence; beyond the second: none
    agree_deg: tuple[float, float] = (1.0, 3.0)
    follow_gain: float = 0.2  # share of a complete view's correction the grasp offset takes on
    seen_low: float = 0.3  # share of the silhouette outside the arm mask below which nothing can be checked...
    seen_high: float = 0.6  # ...and above which the view counts as whole


@dataclass(frozen=True)
class HeldPose:
    """One held frame's answer: the pose, how much to believe it, and why not when not."""

    T_rect_obj: NDArray[np.float64]
    confidence: float
    reason: str


class InHand:
    """The grip's state machine: from the finger encoders, whether the hand holds the object, and its pose there."""

    def __init__(self, rig: StereoRig, robot: UVMSModel, body: Body, params: InHandParams = InHandParams()):
        """The rectified left frame's pose on the vehicle, for placing the hand from the joint angles."""
        self.robot, self.body, self.params = robot, body, params
        self._T_rect_vehicle = rig.T_rect_cam_left @ invert_T(rig.T_vehicle_cam_left)
        self._q = robot.q_from_state(np.eye(4), {})
        self.prior = np.diag([params.prior_rotation] * 3 + [params.prior_translation] * 3)  # (omega, v), the optimizer's twist order
        self.reset()

    def reset(self) -> None:
        """No grip, no finger history."""
        self.T_hand_obj: NDArray[np.float64] | None = None  # the grasp offset while the hand holds the object
        self._T_rect_hand: NDArray[np.float64] | None = None
        self._fingers: NDArray[np.float64] | None = None  # all finger joints at the previous frame
        self._most_open: NDArray[np.float64] | None = None  # each proximal's most open angle since the hand was last open
        self._grip_j1 = 0.0
        self._closed = False  # every proximal closing_travel_rad in from its most open angle
        self._armed = False  # the hand has been seen open since its last closing: its next closing may begin a grip

    @property
    def holding(self) -> bool:
        """Whether the hand holds the object now."""
        return self.T_hand_obj is not None

    @property
    def doubted(self) -> bool:
        """The hand has closed (since it was last seen open) without a grip on the tracked pose: the object may be in it."""
        return self._closed and not self.holding

    def predict(self, joint_names: tuple[str, ...], joint_angles: NDArray[np.float64], T_rect_obj: NDArray[np.float64] | None) -> NDArray[np.float64] | None:
        """This frame's pose of the object in the hand (rectified left frame), or None when the hand does not hold it.

        `T_rect_obj`: the tracker's accepted estimate from the previous frame (None if it has none), from which a grip that
        begins now takes its offset."""
        angles = dict(zip(joint_names, np.asarray(joint_angles, float), strict=True))
        if not all(j in angles for j in FINGER_JOINTS):  # a robot state without the fingers says nothing about a grip
            self.reset()
            return None
        fingers = np.array([angles[j] for j in FINGER_JOINTS])
        proximal = np.array([angles[j] for j in PROXIMALS])
        settled = self._fingers is not None and float(np.max(np.abs(fingers - self._fingers))) <= self.params.settled_rad
        self._fingers = fingers
        self._T_rect_hand = self._hand(angles)
        if self.holding:
            if float(np.mean(proximal)) <= self._grip_j1 - self.params.release_travel_rad:
                self.T_hand_obj, self._most_open, self._closed, self._armed = None, proximal, False, True
                return None
            return self._T_rect_hand @ self.T_hand_obj
        first = self._most_open is None
        self._most_open = proximal if first else np.minimum(self._most_open, proximal)
        self._closed = not first and bool(np.all(proximal - self._most_open >= self.params.closing_travel_rad))
        if not self._closed:
            self._armed = True
            return None
        if not (settled and self._armed):
            return None
        self._armed = False  # this closing's one chance: the estimate at the moment the fingers stopped
        if T_rect_obj is None or not self._between_fingers(T_rect_obj):
            return None
        self.T_hand_obj = invert_T(self._T_rect_hand) @ T_rect_obj
        self._grip_j1 = float(np.mean(proximal))
        return np.array(T_rect_obj, float)

    def judge(self, predicted: NDArray[np.float64], refined: Refinement, evidence: dict[str, EvidenceImage]) -> HeldPose:
        """The held pose of this frame from the hand's prediction and its refinement on the visible parts; the offset follows accepted evidence."""
        p = self.params
        iou = weaker_iou(refined.silhouettes, evidence)
        seen = min(_visible_share(refined.contours[side].silhouette, evidence[side]) for side in SIDES)
        if seen < p.seen_low:
            return HeldPose(predicted, 0.0, f"held: {100 * seen:.0f} % of the object visible between the fingers, pose from the hand's kinematics")
        if iou < p.accept_iou:
            return HeldPose(predicted, 0.0, f"held: silhouette IoU {iou:.2f} too low, pose from the hand's kinematics")
        if seen >= p.seen_high and not any(_cut_by_border(refined.contours[side].silhouette) for side in SIDES):
            self.T_hand_obj = _blend(self.T_hand_obj, invert_T(self._T_rect_hand) @ refined.T_rect_obj, p.follow_gain)
        view = ramp(seen, p.seen_low, p.seen_high)
        T_data = refined.T_rect_obj @ se3_exp(refined.data_pull)  # where the data alone would take it
        agreement = stability(predicted, T_data, p.agree_m, p.agree_deg)
        moved_mm = 1e3 * float(np.linalg.norm(T_data[:3, 3] - predicted[:3, 3]))
        reason = "" if agreement > 0.0 else f"held: the view puts the object {moved_mm:.0f} mm from the hand's kinematics"
        return HeldPose(refined.T_rect_obj, confidence_from_iou(iou) * agreement * view, reason)

    def _hand(self, angles: dict[str, float]) -> NDArray[np.float64]:
        """The grasp frame in the rectified left frame, from the joint angles (the vehicle frame is enough)."""
        q = self._q.copy()
        for name, angle in angles.items():
            q[self.robot.joint_q_index(name)] = angle
        self.robot.forward(q)
        return self._T_rect_vehicle @ self.robot.T_world_frame(HAND_FRAME)

    def _between_fingers(self, T_rect_obj: NDArray[np.float64]) -> bool:
        """The object's surface at this pose reaches within `reach_m` of the grasp frame."""
        points = transform_points(T_rect_obj, self.body.surface_points)
        return float(np.min(np.linalg.norm(points - self._T_rect_hand[:3, 3], axis=1))) <= self.params.reach_m


def _blend(T_from: NDArray[np.float64], T_to: NDArray[np.float64], gain: float) -> NDArray[np.float64]:
    """`T_from` moved `gain` of the way to `T_to` (rotation along the geodesic, translation on the line)."""
    step = Rotation.from_matrix(T_from[:3, :3].T @ T_to[:3, :3]).as_rotvec()
    R = T_from[:3, :3] @ Rotation.from_rotvec(gain * step).as_matrix()
    return make_T(R, T_from[:3, 3] + gain * (T_to[:3, 3] - T_from[:3, 3]))


def _cut_by_border(silhouette: NDArray[np.uint8]) -> bool:
    """Whether the silhouette reaches the image border (part of the object lies outside the image)."""
    return bool(silhouette[0].any() or silhouette[-1].any() or silhouette[:, 0].any() or silhouette[:, -1].any())


def _visible_share(silhouette: NDArray[np.uint8], evidence: EvidenceImage) -> float:
    """The share of the silhouette's pixels in the evidence's ROI that the arm mask leaves visible."""
    h, w = evidence.probability.shape
    inside = silhouette[evidence.y0 : evidence.y0 + h, evidence.x0 : evidence.x0 + w].astype(bool)
    total = np.count_nonzero(inside)
    return float(np.count_nonzero(inside & (evidence.masked == 0)) / total) if total else 0.0
