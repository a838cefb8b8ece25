"""The grip's state machine: when the hand holds the object (finger encoders), where the object is then, and how much to believe it."""

import numpy as np
import pytest

from maris_vision.geometry import invert_T, make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.paths import DEFAULT_RIG
from maris_vision.perception.body import Body
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.in_hand import InHand
from maris_vision.perception.modalities.base import NormalEquations
from maris_vision.perception.optimizer import Refinement
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import ARM_JOINTS, FINGER_JOINTS, UVMSModel

# The arm reaching forward-down into the cameras' view (the default scene's posture).
REACH = np.array([0.0, 0.55, 0.0, 0.85, 0.0, 0.35, 0.0])
OPEN, CLOSED = -1.2, 0.02  # proximal angles: the floor pre-shape, and a power grasp of a 10 cm pipe
NAMES = ARM_JOINTS + FINGER_JOINTS


@pytest.fixture(scope="module")
def setup():
    rig, robot = StereoRig.load(DEFAULT_RIG), UVMSModel()
    return rig, robot, Body(load_object("pipe_orange"))


def angles(j1: float, arm=REACH, j2: float = 0.0):
    return np.concatenate([arm, [j1 if name.endswith("_j1") else j2 for name in FINGER_JOINTS]])


def hand_in_rect(rig, robot, arm) -> np.ndarray:
    """The grasp frame in the rectified left frame, computed here from the robot model and the rig."""
    robot.forward(robot.q_from_state(np.eye(4), dict(zip(ARM_JOINTS, arm))))
    return rig.T_rect_cam_left @ invert_T(rig.T_vehicle_cam_left) @ robot.T_world_frame("grasp")


def in_the_hand(rig, robot, arm=REACH) -> np.ndarray:
    """The pipe with its axis through the grasp frame, along the frame's y (as the power grasp holds it)."""
    return hand_in_rect(rig, robot, arm) @ make_T(rotation_about_axis([1.0, 0.0, 0.0], np.pi / 2), np.zeros(3))


def close_hand(grip, T_obj):
    """Open, closing, closed frames; the answers of each."""
    return [grip.predict(NAMES, angles(j1, j2=0.9 * (j1 > -0.1)), T_obj) for j1 in (OPEN, OPEN, -0.7, -0.2, CLOSED, CLOSED)]


def test_the_grip_begins_once_the_fingers_closed_and_stopped_on_the_object_and_follows_the_hand(setup):
    rig, robot, body = setup
    grip, T_obj = InHand(rig, robot, body), in_the_hand(rig, robot)
    answers = close_hand(grip, T_obj)
    assert all(a is None for a in answers[:-1]), "no grip while the fingers are open or still moving"
    assert grip.holding and not grip.doubted and np.allclose(answers[-1], T_obj)
    # The arm lifts: the object moves exactly as the hand does, whatever the tracker last believed.
    lifted = REACH + np.array([0.0, -0.3, 0.0, 0.2, 0.0, 0.1, 0.0])
    T_held = grip.predict(NAMES, angles(CLOSED, lifted, 0.9), None)
    hand_before, hand_after = hand_in_rect(rig, robot, REACH), hand_in_rect(rig, robot, lifted)
    assert np.allclose(T_held, hand_after @ invert_T(hand_before) @ T_obj, atol=1e-9)
    assert np.linalg.norm(T_held[:3, 3] - T_obj[:3, 3]) > 0.05, "the test's lift must move the hand"
    # The fingers open: the grip ends, and a closing from there starts a new one only after they stop again.
    assert grip.predict(NAMES, angles(-0.5, lifted), T_held) is None and not grip.holding
    assert grip.predict(NAMES, angles(CLOSED, lifted, 0.9), T_held) is None
    assert grip.predict(NAMES, angles(CLOSED, lifted, 0.9), T_held) is not None


def test_no_grip_on_nothing_on_a_hand_never_seen_open_or_without_finger_encoders(setup):
    rig, robot, body = setup
    T_obj = in_the_hand(rig, robot)
    far = make_T(np.eye(3), [0.0, 0.0, 0.5]) @ T_obj
    grip = InHand(rig, robot, body)
    assert close_hand(grip, far)[-1] is None and not grip.holding, "the object is not between the fingers"
    assert grip.doubted, "a hand closed on something the tracker cannot place: the resting estimate is in doubt"
    assert grip.predict(NAMES, angles(CLOSED, j2=0.9), T_obj) is None and grip.doubted, "a later estimate may have moved with the hand"
    assert grip.predict(NAMES, angles(OPEN), far) is None and not grip.doubted, "open again: the object rests"
    grip = InHand(rig, robot, body)
    assert close_hand(grip, None)[-1] is None and not grip.holding, "no estimate to take the offset from"
    grip = InHand(rig, robot, body)  # a dataset's fixed half-closed fingers: never a closing
    assert all(grip.predict(NAMES, angles(0.15, j2=0.35), T_obj) is None for _ in range(5)) and not grip.holding and not grip.doubted
    grip = InHand(rig, robot, body)
    close_hand(grip, T_obj)
    assert grip.holding
    assert grip.predict(ARM_JOINTS, REACH, T_obj) is None and not grip.holding, "a state without the fingers ends the grip"


def _refinement(body, rig, T) -> Refinement:
    contours = {side: body.contour(T, P, rig.size) for side, P in (("left", rig.P1), ("right", rig.P2))}
    return Refinement(T, NormalEquations.zero(), contours, 1, np.zeros(6))


def _evidence(refined: Refinement, masked_share: float) -> dict[str, EvidenceImage]:
    """Evidence that sees exactly the silhouette, with the top `masked_share` of its rows under the arm mask."""
    out = {}
    for side in SIDES:
        silhouette = refined.contours[side].silhouette.astype(bool)
        rows = np.flatnonzero(silhouette.any(axis=1))
        arm = np.zeros_like(silhouette)
        arm[: rows[0] + int(masked_share * (rows[-1] - rows[0] + 1))] = True
        out[side] = EvidenceImage.of(silhouette.astype(np.float32), (0, 0, silhouette.shape[1], silhouette.shape[0]), arm)
    return out


def test_a_held_pose_is_believed_only_as_far_as_it_was_seen_and_agrees_with_the_hand(setup):
    rig, robot, body = setup
    grip, T_obj = InHand(rig, robot, body), in_the_hand(rig, robot)
    close_hand(grip, T_obj)
    offset = grip.T_hand_obj.copy()
    refined = _refinement(body, rig, T_obj)
    seen = grip.judge(T_obj, refined, _evidence(refined, 0.0))
    assert seen.confidence > 0.9 and seen.reason == "" and np.allclose(seen.T_rect_obj, T_obj)
    hidden = grip.judge(T_obj, refined, _evidence(refined, 0.9))
    assert hidden.confidence == 0.0 and "visible" in hidden.reason and np.allclose(hidden.T_rect_obj, T_obj)
    # The view pulls the pipe 2 cm along the hand: too far from the hand to trust. The metre-long pipe runs out of the
    # image here, and a view the border cuts never moves the grasp offset (it pulls a body along its axis).
    pulled = make_T(np.eye(3), [0.02, 0.0, 0.0]) @ T_obj
    moved = grip.judge(T_obj, _refinement(body, rig, pulled), _evidence(_refinement(body, rig, pulled), 0.0))
    assert moved.confidence == 0.0 and np.allclose(moved.T_rect_obj, pulled) and "20 mm" in moved.reason
    assert np.allclose(grip.T_hand_obj, offset)
    # The prior held the pose on the prediction, but the data alone pull 2 cm away: that is disagreement too.
    held_back = Refinement(T_obj, NormalEquations.zero(), refined.contours, 1, np.r_[0.0, 0.0, 0.0, 0.02, 0.0, 0.0])
    pulled_back = grip.judge(T_obj, held_back, _evidence(refined, 0.0))
    assert pulled_back.confidence == 0.0 and "20 mm" in pulled_back.reason and np.allclose(pulled_back.T_rect_obj, T_obj)


def test_a_complete_view_moves_the_grasp_offset_a_share_of_the_way(setup):
    rig, robot, _ = setup
    can = Body(load_object("can"))
    grip, T_obj = InHand(rig, robot, can), in_the_hand(rig, robot)
    close_hand(grip, T_obj)
    slipped = make_T(np.eye(3), [0.006, 0.0, 0.0]) @ T_obj
    refined = _refinement(can, rig, slipped)
    answer = grip.judge(T_obj, refined, _evidence(refined, 0.0))
    assert 0.0 < answer.confidence < 0.9, "a 6 mm correction is believed only in part"
    gain = grip.params.follow_gain
    assert np.allclose(grip.predict(NAMES, angles(CLOSED, j2=0.9), None)[:3, 3], T_obj[:3, 3] + gain * (slipped[:3, 3] - T_obj[:3, 3]), atol=1e-9)
