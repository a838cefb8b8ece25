"""Metrics against hand-computed cases, the pipe's symmetries included."""

import numpy as np
import pytest

from maris_vision.datasets.metrics import (
    FrameErrors,
    Symmetry,
    TrackedFrame,
    add,
    add_s,
    auc,
    band,
    breakdown,
    frame_errors,
    mspd,
    mssd,
    pose_error,
    sequence_figures,
    wrong_while_tracking_rate,
)
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object

K = np.array([[550.0, 0, 320], [0, 550.0, 240], [0, 0, 1]])
# A square of points in the object's z = 0 plane, 1 m in front of the camera.
SQUARE = np.array([[x, y, 0.0] for x in (-0.1, 0.1) for y in (-0.1, 0.1)])
T_GT = make_T(np.eye(3), [0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def pipe():
    model = load_object("pipe_orange")
    return model, Symmetry.of(model)


def test_identity_has_no_error(pipe):
    model, sym = pipe
    e = frame_errors(T_GT, T_GT, model.vertices, K, model.diameter_m, sym)
    assert e.rotation_deg == pytest.approx(0, abs=1e-9) and e.translation_m == pytest.approx(0, abs=1e-12)
    assert e.add_m == e.add_s_m == e.mssd_m == e.mspd_px == pytest.approx(0, abs=1e-12)


def test_translation_by_hand():
    T_est = make_T(np.eye(3), [0.01, 0.0, 1.0])
    assert pose_error(T_est, T_GT) == pytest.approx((0.0, 0.01))
    assert add(T_est, T_GT, SQUARE) == pytest.approx(0.01)
    assert mssd(T_est, T_GT, SQUARE) == pytest.approx(0.01)
    assert mspd(T_est, T_GT, SQUARE, K) == pytest.approx(550.0 * 0.01)  # every point at depth 1 m
    assert add_s(T_est, T_GT, SQUARE) == pytest.approx(0.01)  # the square's nearest points are 0.2 m apart


def test_rotation_by_hand():
    T_est = T_GT @ make_T(rotation_about_axis([0, 0, 1], np.deg2rad(10)), [0, 0, 0])
    rot, trans = pose_error(T_est, T_GT)
    assert rot == pytest.approx(10.0) and trans == pytest.approx(0.0, abs=1e-12)
    radius = np.hypot(0.1, 0.1)
    assert add(T_est, T_GT, SQUARE) == pytest.approx(2 * radius * np.sin(np.deg2rad(5)))


def test_pipe_rotation_about_its_axis_and_end_for_end_flip_are_no_error(pipe):
    model, sym = pipe
    spin = make_T(rotation_about_axis([0, 0, 1], np.deg2rad(33)), [0, 0, 0])
    flip = make_T(rotation_about_axis([1, 0, 0], np.pi), [0, 0, 0])
    about_axis = T_GT @ spin
    for T_est in (about_axis, T_GT @ flip, T_GT @ flip @ spin):
        rot, trans = pose_error(T_est, T_GT, sym)
        assert rot == pytest.approx(0.0, abs=1e-6) and trans == pytest.approx(0.0, abs=1e-12)
        # Discretised at 1 deg: at most the chord of half a step on the 50 mm radius.
        assert mssd(T_est, T_GT, model.vertices, sym) < 0.05 * 2 * np.sin(np.deg2rad(0.25)) + 1e-9
    # ADD does not know the symmetry; ADD-S does (up to the mesh's vertex spacing).
    assert add(about_axis, T_GT, model.vertices) > 0.02
    assert add_s(about_axis, T_GT, model.vertices) < 0.004


def test_pipe_tilt_is_measured_exactly_through_its_axis_symmetry(pipe):
    _, sym = pipe
    tilt = make_T(rotation_about_axis([1, 0, 0], np.deg2rad(4)), [0, 0, 0])
    spin = make_T(rotation_about_axis([0, 0, 1], np.deg2rad(57)), [0, 0, 0])
    rot, _ = pose_error(T_GT @ spin @ tilt, T_GT, sym)
    assert rot == pytest.approx(4.0, abs=1e-6)
    assert pose_error(T_GT @ spin @ tilt, T_GT)[0] > 50  # without the symmetry, the spin counts


def test_success_criteria_boundaries():
    def errors(rot, trans, add_value=0.0, diameter=0.2):
        return FrameErrors(rot, trans, add_value, add_value, 0, 0, diameter, symmetric=False)

    assert errors(5.0, 0.05).rbot_success and not errors(5.1, 0.01).rbot_success and not errors(1, 0.051).rbot_success
    assert errors(5.0, 0.010).grasp_ready and not errors(1.0, 0.011).grasp_ready
    assert errors(0, 0, add_value=0.019).add_success and not errors(0, 0, add_value=0.0201).add_success


def test_auc_by_hand():
    assert auc([0.0, 0.0], 0.1) == pytest.approx(1.0)
    assert auc([1.0], 0.1) == pytest.approx(0.0)
    assert auc([0.0, 0.2], 0.1) == pytest.approx(0.5)
    assert auc([0.05], 0.1) == pytest.approx(0.5, abs=1e-3)  # wrong below 0.05, right above


def test_sequence_figures_by_hand():
    frames = [
        TrackedFrame(10.0, "searching", np.inf),
        TrackedFrame(10.1, "tracking", 0.20),  # confident but wrong
        TrackedFrame(10.2, "tracking", 0.03),  # first correct lock, 0.2 s in
        TrackedFrame(10.3, "lost", np.inf),
        TrackedFrame(10.4, "tracking", 0.01),
    ]
    figures = sequence_figures(frames)
    assert figures.initialised and figures.time_to_first_lock_s == pytest.approx(0.2)
    assert (figures.wrong_while_tracking_frames, figures.tracking_frames) == (1, 3)
    never = sequence_figures([TrackedFrame(0.0, "searching", np.inf), TrackedFrame(0.1, "tracking", np.inf)])
    assert not never.initialised and never.time_to_first_lock_s == np.inf and never.wrong_while_tracking_frames == 1
    assert wrong_while_tracking_rate([figures, never]) == pytest.approx(2 / 4)


def test_bands_and_breakdown():
    edges = [0.5, 1.0, 1.5, 2.0]
    assert [band(v, edges) for v in (0.4, 0.5, 1.2, 1.99, 2.5)] == ["< 0.5", "[0.5, 1)", "[1, 1.5)", "[1.5, 2)", ">= 2"]
    items = [("clear", 1.0), ("turbid", 0.0), ("clear", 0.0)]
    assert breakdown(items, key=lambda i: i[0], figure=lambda g: float(np.mean([i[1] for i in g]))) == {"clear": 0.5, "turbid": 0.0}



def _pixels(p):
    uvw = p @ K.T
    return uvw[:, :2] / uvw[:, 2:3]


@pytest.mark.parametrize("name", ["pipe_orange", "box", "t_junction"])
def test_mssd_and_mspd_equal_the_search_over_every_symmetry_and_point(name):
    """The bounded search gives exactly the minimum over all discretised symmetries of the maximum over all points."""
    model = load_object(name)
    symmetry = Symmetry.of(model)
    points = np.asarray(model.vertices[:: max(1, len(model.vertices) // 500)], dtype=float)
    rng = np.random.default_rng(5)
    for spread in (0.05, 3.0):  # near the truth, and anywhere
        T_gt = make_T(rotation_about_axis(rng.normal(size=3), rng.uniform(0, np.pi)), [0.1, -0.05, 1.5])
        T_est = make_T(rotation_about_axis(rng.normal(size=3), spread) @ T_gt[:3, :3], T_gt[:3, 3] + rng.normal(size=3) * 0.03)
        p_est = points @ T_est[:3, :3].T + T_est[:3, 3]
        brute_m, brute_px = [], []
        for S in symmetry.discretised:
            T = T_gt @ S
            p_gt = points @ T[:3, :3].T + T[:3, 3]
            brute_m.append(np.linalg.norm(p_est - p_gt, axis=1).max())
            brute_px.append(np.linalg.norm(_pixels(p_est) - _pixels(p_gt), axis=1).max())
        assert mssd(T_est, T_gt, points, symmetry) == pytest.approx(min(brute_m), rel=1e-12)
        assert mspd(T_est, T_gt, points, K, symmetry) == pytest.approx(min(brute_px), rel=1e-12)
