"""The tracker's geometry: SE(3) exponential, exact contours, line fits, Gauss-Newton convergence, covariance."""

import cv2
import numpy as np
import pytest
import trimesh
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from maris_vision.errors import MarisError
from maris_vision.geometry import make_T, rotation_about_axis, se3_exp, skew
from maris_vision.objects.model import load_object
from maris_vision.paths import DEFAULT_RIG
from maris_vision.perception.body import Body, projection
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.modalities.base import Iteration, Measurements, Modality, NormalEquations, twist_rows
from maris_vision.perception.modalities.depth import DepthModality
from maris_vision.perception.modalities.region import LineFit, RegionModality, RegionParams, region_modalities
from maris_vision.perception.optimizer import Optimizer, OptimizerParams
from maris_vision.perception.quality import UNCONSTRAINED_ROTATION_VAR, covariance_cam, silhouette_iou
from maris_vision.perception.roi_stereo import DisparityImage
from maris_vision.rig import StereoRig

RIG = StereoRig.load(DEFAULT_RIG)
PROJECTIONS = {"left": RIG.P1, "right": RIG.P2}
UNBIASED = region_modalities(PROJECTIONS, RIG.size, RegionParams(edge_bias_px=0.0))  # the synthetic evidence has no network's edge bias
LEFT = UNBIASED[0]


@pytest.fixture(scope="module")
def pipe() -> Body:
    return Body(load_object("pipe_orange"))


@pytest.fixture(scope="module")
def amphora() -> Body:
    return Body(load_object("amphora"))


def _pose(distance: float = 1.4) -> np.ndarray:
    R = rotation_about_axis([0.3, 1.0, 0.2], 1.2)
    return make_T(R, [0.05, -0.03, distance])


def _lines(modality: RegionModality, T: np.ndarray, contour, evidence: EvidenceImage, step_px: float) -> LineFit:
    """The modality's line fits for the contour projected at T."""
    uv = projection(modality.P, contour.points_obj @ T[:3, :3].T + T[:3, 3])
    return modality.fit_lines(uv, contour.normals_uv, evidence, step_px)


def _evidence(body: Body, T: np.ndarray) -> dict[str, EvidenceImage]:
    """Probability images of the body's true silhouettes, softened as a network's output would be."""
    out = {}
    for side, P in PROJECTIONS.items():
        mask = body.coverage(T, P, RIG.size)
        prob = 0.05 + 0.9 * cv2.GaussianBlur(mask, (0, 0), 1.0)
        out[side] = EvidenceImage.of(prob, (0, 0, *RIG.size), None)
    return out


def test_se3_exp_matches_the_matrix_exponential():
    rng = np.random.default_rng(0)
    for _ in range(5):
        xi = rng.normal(size=6)
        twist = np.zeros((4, 4))
        twist[:3, :3], twist[:3, 3] = skew(xi[:3]), xi[3:]
        np.testing.assert_allclose(se3_exp(xi), expm(twist), atol=1e-10)
    np.testing.assert_allclose(se3_exp(np.r_[1e-12, 0, 0, 1, 2, 3])[:3, 3], [1, 2, 3], atol=1e-9)


def test_a_mesh_with_a_hole_is_refused(tmp_path):
    box = trimesh.creation.box([0.1, 0.1, 0.1])
    box.update_faces(np.arange(len(box.faces)) != 0)  # one face removed: not watertight
    path = tmp_path / "open_box.obj"
    box.export(path)
    with pytest.raises(MarisError, match="not watertight"):
        Body(load_object(path))


def test_contour_points_lie_on_the_outline_with_outward_normals(amphora):
    T = _pose()
    contour = amphora.contour(T, RIG.P1, RIG.size)
    assert len(contour.uv) > 50
    sil = contour.silhouette
    edge = cv2.morphologyEx(sil, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8))
    distance = cv2.distanceTransform(1 - edge, cv2.DIST_L2, 3)
    u, v = np.round(contour.uv).astype(int).T
    assert np.percentile(distance[v, u], 95) <= 1.5
    out = np.round(contour.uv + 4 * contour.normals_uv).astype(int)
    inside = np.round(contour.uv - 4 * contour.normals_uv).astype(int)
    assert sil[out[:, 1], out[:, 0]].mean() < 0.05 and sil[inside[:, 1], inside[:, 0]].mean() > 0.95
    np.testing.assert_allclose(projection(RIG.P1, contour.points_obj @ T[:3, :3].T + T[:3, 3]), contour.uv, atol=0.05)


def test_line_fits_see_the_edge_beyond_a_shrunken_contour(pipe):
    T = _pose()
    evidence = _evidence(pipe, T)
    further = T.copy()
    further[:3, 3] *= 1.05  # 5 % further away: the projected outline shrinks, the true edge is outside it
    contour = pipe.contour(further, RIG.P1, RIG.size)
    lines = _lines(LEFT, further, contour, evidence["left"], 1.0)
    assert np.median(lines.displacement) > 0.3


def test_an_evidence_image_states_its_own_edge_bias(pipe):
    T = _pose()
    contour = pipe.contour(T, RIG.P1, RIG.size)
    plain = _evidence(pipe, T)["left"]
    unbiased = _lines(LEFT, T, contour, plain, 1.0)
    fat = EvidenceImage(plain.probability, plain.x0, plain.y0, plain.masked, edge_bias_px=0.5)
    corrected = _lines(LEFT, T, contour, fat, 1.0)  # the image's bias wins over the modality's 0
    np.testing.assert_allclose(corrected.displacement, unbiased.displacement - 0.5)


@pytest.mark.parametrize("step_px, hard", [(1.0, False), (4.0, False), (1.0, True)])
def test_line_fits_match_the_posterior_computed_from_float64_logarithms(pipe, step_px, hard):
    T = _pose()
    further = T.copy()
    further[:3, 3] *= 1.03
    contour = pipe.contour(further, RIG.P1, RIG.size)
    if hard:  # certain pixels (clipped to probability_clip) inside a region of interest, the arm masking a corner
        x0, y0, x1, y1 = 100, 60, 560, 420
        arm = np.zeros(RIG.size[::-1], bool)
        arm[:240, :320] = True
        evidence = EvidenceImage.of(pipe.coverage(T, RIG.P1, RIG.size)[y0:y1, x0:x1].round(), (x0, y0, x1, y1), arm)
    else:
        evidence = _evidence(pipe, T)["left"]
    uv = projection(RIG.P1, contour.points_obj @ further[:3, :3].T + further[:3, 3])
    p = LEFT.params
    lines = LEFT.fit_lines(uv, contour.normals_uv, evidence, step_px)
    assert len(lines.index) > 50
    # The same posterior written out in the log domain, in float64, from the same samples.
    steps = np.arange(p.samples) - (p.samples - 1) / 2.0
    offsets = steps[p.offset_margin : p.samples - p.offset_margin]
    at = uv[lines.index, None, :] + step_px * steps[None, :, None] * contour.normals_uv[lines.index, None, :]
    mapx, mapy = (at[..., 0] - evidence.x0).astype(np.float32), (at[..., 1] - evidence.y0).astype(np.float32)
    samples = cv2.remap(evidence.probability, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.5)
    prob = np.clip(samples.astype(np.float64), p.probability_clip, 1 - p.probability_clip)
    slope = max(p.slope_px / step_px, 0.5)
    h = 0.5 - 0.5 * np.tanh((steps[:, None] - offsets[None, :]) / (2.0 * slope))
    log_like = np.log(prob[:, :, None] * h + (1 - prob[:, :, None]) * (1 - h)).sum(axis=1)
    posterior = np.exp(log_like - log_like.max(axis=1, keepdims=True))
    posterior /= posterior.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(lines.displacement, step_px * (posterior @ offsets), atol=1e-4)
    variance = step_px**2 * (posterior @ offsets**2 - (posterior @ offsets) ** 2) + p.variance_floor_px2
    np.testing.assert_allclose(lines.variance, variance, atol=2e-3)


def test_a_step_model_whose_likelihood_would_underflow_is_refused():
    with pytest.raises(ValueError, match="underflow"):
        RegionModality("left", RIG.P1, RIG.size, RegionParams(samples=41, probability_clip=0.01))


def test_huber_weights_bound_the_pull_of_a_far_edge(pipe):
    T = _pose()
    contour = pipe.contour(T, RIG.P1, RIG.size)
    ev = _evidence(pipe, T)["left"]
    one = contour.subset(slice(0, 1))
    # The line's edge where the true one is, then pushed 6 samples outward by a blob next to it.
    u, v = np.round(one.uv[0] + 4.0 * one.normals_uv[0]).astype(int)
    prob = ev.probability.copy()
    cv2.circle(prob, (int(u), int(v)), 4, 0.95, -1)
    pushed = EvidenceImage(prob, ev.x0, ev.y0, ev.masked)
    robust = RegionModality("left", RIG.P1, RIG.size, RegionParams(edge_bias_px=0.0))
    plain = RegionModality("left", RIG.P1, RIG.size, RegionParams(edge_bias_px=0.0, huber_samples=0.0))
    measurements, iteration = Measurements({"left": pushed}), Iteration(1.0, {"left": one})
    eq_robust, eq_plain = (m.equations(T, measurements, iteration) for m in (robust, plain))
    lines = _lines(robust, T, one, pushed, 1.0)
    assert lines.displacement[0] > 4.0
    ratio = np.trace(eq_robust.H) / np.trace(eq_plain.H)
    np.testing.assert_allclose(ratio, 2.0 / abs(lines.displacement[0]), rtol=1e-6)


@pytest.mark.parametrize("name", ["pipe_orange", "amphora"])
def test_gauss_newton_converges_from_a_perturbed_pose(name):
    body = Body(load_object(name))
    T_true = _pose()
    optimizer = Optimizer(body, PROJECTIONS, RIG.size, UNBIASED)
    start = T_true @ se3_exp([0.04, -0.03, 0.02, 0.015, -0.01, 0.02])
    refined = optimizer.refine(start, Measurements(_evidence(body, T_true)))
    err_t = np.linalg.norm(refined.T_rect_obj[:3, 3] - T_true[:3, 3])
    assert err_t < 0.006  # 0.4 % of the range: what the evidence's own rasterisation error allows
    assert min(silhouette_iou(refined.contours[s].silhouette, _evidence(body, T_true)[s]) for s in PROJECTIONS) > 0.9


def _wheel_pose() -> np.ndarray:
    """The valve wheel on the floor seen from about 50 deg above it, 1.5 m away: its rim a few pixels thick."""
    return make_T(rotation_about_axis([1.0, 0.0, 0.0], np.radians(-130.0)), [0.02, 0.01, 1.5])


def test_a_coarse_line_across_a_thin_bar_fits_the_bar_not_a_step():
    """A bar 6 px wide seen by a line sampled 4 px apart: a step slid over it lands between the bar's two edges,
    the bar's own profile (its runs) finds the near edge."""
    w, h = RIG.size
    prob = np.full((h, w), 0.05, np.float32)
    prob[:, 300:306] = 0.95  # the bar: object from column 300 to 305, its outer edge at u = 305.5
    evidence = EvidenceImage.of(prob, (0, 0, w, h), None)
    uv, normal = np.array([[305.5, 240.0]]), np.array([[1.0, 0.0]])
    runs = (np.array([6.0]), np.array([np.inf]))  # the bar, and nothing beyond the edge
    as_step = LEFT.fit_lines(uv, normal, evidence, 4.0)
    as_bar = LEFT.fit_lines(uv, normal, evidence, 4.0, runs)
    assert abs(as_bar.displacement[0]) < 1.0
    assert abs(as_step.displacement[0]) > 2.0


def test_the_contour_measures_how_thick_the_silhouette_is_behind_each_point():
    wheel = Body(load_object("valve_wheel"))
    contour = wheel.contour(_wheel_pose(), RIG.P1, RIG.size)
    assert np.all(contour.inside_run_px >= 1) and np.all(contour.outside_run_px >= 1)
    assert np.median(contour.inside_run_px) < 20  # rim and spokes: thin
    pipe = Body(load_object("pipe_orange")).contour(_pose(), RIG.P1, RIG.size)
    assert np.median(pipe.inside_run_px) > 25 and np.isinf(np.median(pipe.outside_run_px))  # nothing within reach outside


def test_a_wheel_stays_where_its_evidence_is_and_returns_there_from_off_it():
    """The rim and spokes are thinner than a coarse line: fitted as steps, the coarse spacings pulled the
    wheel tens of millimetres and degrees off even from its true pose."""
    wheel = Body(load_object("valve_wheel"))
    T_true = _wheel_pose()
    evidence = Measurements(_evidence(wheel, T_true))
    optimizer = Optimizer(wheel, PROJECTIONS, RIG.size, UNBIASED)
    for start in (T_true, T_true @ se3_exp([0.1, -0.08, 0.05, 0.01, -0.01, 0.02])):
        refined = optimizer.refine(start, evidence)
        rotation = Rotation.from_matrix(T_true[:3, :3].T @ refined.T_rect_obj[:3, :3]).magnitude()
        assert np.linalg.norm(refined.T_rect_obj[:3, 3] - T_true[:3, 3]) < 0.006 and np.degrees(rotation) < 1.0


def test_refinement_stops_early_once_its_steps_are_negligible(pipe):
    T_true = _pose()
    evidence = _evidence(pipe, T_true)
    start = T_true @ se3_exp([0.01, 0.0, 0.0, 0.005, 0.0, 0.0])
    early = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED).refine(start, Measurements(evidence))
    never = OptimizerParams(converged_rotation_rad=0.0, converged_translation_m=0.0)
    full = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED, params=never).refine(start, Measurements(evidence))
    assert full.iterations == len(never.schedule.steps_px)
    assert early.iterations < full.iterations
    assert np.linalg.norm(early.T_rect_obj[:3, 3] - full.T_rect_obj[:3, 3]) < 5e-4


def test_an_evidence_image_leaves_masked_pixels_uninformative_and_the_callers_array_alone():
    probability = np.full((4, 6), 0.9, np.float32)
    arm = np.zeros((10, 10), bool)
    arm[3, 4] = True  # inside the ROI at its row 1, column 2
    evidence = EvidenceImage.of(probability, (2, 2, 8, 6), arm)
    assert evidence.probability[1, 2] == 0.5 and evidence.masked[1, 2] == 1.0
    assert np.count_nonzero(evidence.probability != 0.9) == 1 and evidence.masked.sum() == 1.0
    assert np.all(probability == 0.9)


def test_the_pipe_does_not_spin_about_its_axis(pipe):
    """The spin is unobservable: the damped update leaves it where the prediction put it."""
    T_true = _pose()
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED)
    refined = optimizer.refine(T_true, Measurements(_evidence(pipe, T_true)))
    rotation = Rotation.from_matrix(T_true[:3, :3].T @ refined.T_rect_obj[:3, :3]).as_rotvec()  # object frame
    assert abs(np.degrees(rotation @ pipe.symmetry_axes[0])) < 0.05
    # The tilt the synthetic evidence leaves (0.4 deg; 0.56 with the profile fits at the rim's corners) is not the spin.
    assert np.degrees(np.linalg.norm(rotation)) < 1.0


def test_covariance_reports_the_unobservable_spin_as_unconstrained(pipe):
    T_true = _pose()
    refined = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED).refine(T_true, Measurements(_evidence(pipe, T_true)))
    cov = covariance_cam(refined.equations.H, T_true[:3, :3], 1.0, pipe.symmetry_axes)
    axis_cam = T_true[:3, :3] @ pipe.symmetry_axes[0]
    spin_var = axis_cam @ cov[3:, 3:] @ axis_cam
    assert spin_var > 0.5 * UNCONSTRAINED_ROTATION_VAR
    assert np.sqrt(np.max(np.linalg.eigvalsh(cov[:3, :3]))) < 0.01  # position is known to better than 1 cm


def test_refinement_from_a_pose_outside_the_view_or_at_the_camera_stays_finite(pipe):
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED)
    evidence = Measurements(_evidence(pipe, _pose()))
    for T in (make_T(np.eye(3), [25.0, 0.0, 1.0]), make_T(np.eye(3), [0.0, 0.0, 0.12])):
        refined = optimizer.refine(T, evidence)
        assert np.all(np.isfinite(refined.T_rect_obj))
        assert (refined.T_rect_obj[:3, :3] @ pipe.centre + refined.T_rect_obj[:3, 3])[2] >= optimizer.params.min_depth_m


@pytest.mark.filterwarnings("error::RuntimeWarning")  # no NaN or wrapped int32 vertex reaches the rasteriser
def test_a_body_reaching_the_camera_plane_has_a_bounded_contour(pipe):
    # The pipe pointing at the camera with its near end a hair in front of it: edges there project
    # millions of pixels long, and sampling them every few pixels once took the service's memory.
    import tracemalloc

    from scipy.spatial.transform import Rotation

    axis = pipe.symmetry_axes[0]
    R = Rotation.align_vectors([[0.0, 0.2, 1.0]], [axis])[0].as_matrix()
    T = make_T(R, np.zeros(3))
    T[:3, 3] = [0.0, 0.0, 1e-7 - pipe.nearest_depth(T)]
    assert pipe.nearest_depth(T) == pytest.approx(1e-7, abs=1e-9)
    tracemalloc.start()
    contour = pipe.contour(T, RIG.P1, RIG.size)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 200e6 and len(contour.uv) <= 200


def test_stereo_depth_pulls_a_prediction_centimetres_off_in_depth_back(pipe, true_disparity):
    """Where the outline says nothing, stereo alone must recover the depth: its gate may not keep only what agrees with the start."""
    T_true = _pose(1.2)
    blank = {side: EvidenceImage.of(np.full((RIG.size[1], RIG.size[0]), 0.5, np.float32), (0, 0, *RIG.size), None) for side in PROJECTIONS}
    depth = DepthModality(pipe, RIG.P1, RIG.baseline_m)
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, [*UNBIASED, depth])
    start = make_T(T_true[:3, :3], T_true[:3, 3] * (1.0 - 0.03 / 1.2))  # 3 cm nearer along the line of sight
    refined = optimizer.refine(start, Measurements(blank, true_disparity(pipe, T_true)))
    # Most of the way: the pose prior (about 3 cm) still holds a share against stereo's sigma.
    # A gate narrowed to 1 cm left it 28 mm off.
    assert abs(refined.T_rect_obj[2, 3] - T_true[2, 3]) < 0.012


def test_stereo_that_spreads_is_trusted_less(pipe, true_disparity):
    """Disparities scattered by 3 px (haze on a plain body) must carry far less information than exact ones."""
    T = _pose(1.2)
    exact = true_disparity(pipe, T)
    noise = np.random.default_rng(4).normal(0.0, 3.0, exact.disparity.shape).astype(np.float32)
    scattered = DisparityImage(exact.disparity + noise, 0, 0)
    depth = DepthModality(pipe, RIG.P1, RIG.baseline_m)
    assert depth.params.disparity_sigma_px == 2.5 and depth.params.spread_factor == 2.5
    along_sight = np.array([0, 0, 0, *(T[:3, 3] / np.linalg.norm(T[:3, 3]))])  # a translation along the line of sight
    no_contours = Iteration(1.0, {})
    information = [along_sight @ depth.equations(T, Measurements({}, d), no_contours).H @ along_sight for d in (exact, scattered)]
    # Along the normals the 3 px scatter spreads the residuals by 1.6 px (the normals face the rays
    # at an angle): sigma 2.5 x 1.6 = 4 px against the floor of 2.5 px, (2.5 / 4)^2 = 0.39.
    assert 0.2 < information[1] / information[0] < 0.5


def test_a_hollow_bodys_inner_wall_is_no_depth_partner(pipe):
    """Stereo sees the pipe's outer wall where its bore's samples project: only the convex hull's samples are partners."""
    outer = pipe.outer_surface()
    radius = np.hypot(pipe.surface_points[:, 0], pipe.surface_points[:, 1])
    on_bore = radius < 0.0431  # the bore's radius is 43 mm, the wall's 50 mm
    assert on_bore.any() and not np.any(outer & on_bore)
    assert np.all(outer[~on_bore])  # the outer wall and the end faces stay
    assert Body(load_object("can")).outer_surface().all()  # a closed convex body keeps every sample


def test_stereo_agreement_tells_the_true_pose_from_a_tilted_or_farther_one(pipe, true_disparity):
    """Detection's depth score: near 1 at the pose the stereo saw, low for a tilt, near 0 for 20 cm farther, 0 without stereo."""
    T = _pose(1.2)
    disparity = true_disparity(pipe, T)
    depth = DepthModality(pipe, RIG.P1, RIG.baseline_m)
    tilted = T @ make_T(rotation_about_axis([1.0, 0.0, 0.0], np.radians(25.0)), np.zeros(3))  # about the pipe's centre
    farther = make_T(T[:3, :3], T[:3, 3] + np.array([0.0, 0.0, 0.2]))  # 9 px less disparity
    assert depth.agreement(T, disparity, 3.0) > 0.9
    assert depth.agreement(tilted, disparity, 3.0) < 0.4
    assert depth.agreement(farther, disparity, 3.0) < 0.1
    assert depth.agreement(T, DisparityImage(np.full_like(disparity.disparity, np.nan), 0, 0), 3.0) == 0.0


class _PointModality(Modality):
    """A modality written outside the package: the object origin pulled to a point (three rows of residuals)."""

    def __init__(self, target: np.ndarray, weight: float):
        self.target, self.weight = target, weight

    def equations(self, T_rect_obj, measurements, iteration):
        residual = T_rect_obj[:3, :3].T @ (self.target - T_rect_obj[:3, 3])  # in the object frame's axes
        J = twist_rows(np.zeros((3, 3)), np.eye(3))  # d(a . origin)/d xi for the object axes a
        return NormalEquations.from_rows(J, residual, np.full(3, self.weight))


def test_a_new_modality_joins_the_optimizer_without_changing_it(pipe):
    """The optimizer sums whatever modalities it holds: one pulling the origin 2 cm sideways moves the refined pose there."""
    T_true = _pose()
    blank = {side: EvidenceImage.of(np.full((RIG.size[1], RIG.size[0]), 0.5, np.float32), (0, 0, *RIG.size), None) for side in PROJECTIONS}
    target = T_true[:3, 3] + np.array([0.02, 0.0, 0.0])
    refined = Optimizer(pipe, PROJECTIONS, RIG.size, [*UNBIASED, _PointModality(target, 1e8)]).refine(T_true, Measurements(blank))
    assert np.linalg.norm(refined.T_rect_obj[:3, 3] - target) < 1e-3
    alone = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED).refine(T_true, Measurements(blank))
    np.testing.assert_allclose(alone.T_rect_obj, T_true, atol=1e-9)  # blank evidence alone says nothing: the pose stays


def _across_the_view(x: float, z: float = 0.7) -> np.ndarray:
    """The pipe lying across the left camera's view, its axis along the image's u (a little tilted), centred at x (m)."""
    return make_T(rotation_about_axis([0, 1, 0], np.pi / 2) @ rotation_about_axis([1, 0, 0], 0.15), [x, 0.0, z])


def _left_end_u(body: Body, T: np.ndarray) -> float:
    """Where the pipe's end at the left of the view projects (u, px)."""
    ends = projection(RIG.P1, np.array([T[:3, :3] @ [0.0, 0.0, s] + T[:3, 3] for s in (-0.5, 0.5)]))
    return float(ends[:, 0].min())


def _end_points(modality: RegionModality, body: Body, T: np.ndarray):
    """The contour drawn at T, and which of its points lie on the left end's rim (near the border, normal pointing off it)."""
    contour = body.contour(T, modality.P, RIG.size)
    return contour, np.flatnonzero((contour.uv[:, 0] < 60.0) & (contour.normals_uv[:, 0] < -0.7))


def test_a_line_whose_edge_may_lie_off_the_image_gives_no_equations(pipe):
    """The true end's centre 24 px off the image, the estimate's 16 px inside it: the rim's lines see object up to the border.

    They say only that the edge lies somewhere beyond it, so they are dropped at every line spacing and
    alone give no gradient and no Hessian. (Fitted with the outside as merely uninformative, they put
    the edge at the border with a variance of about a pixel.)"""
    T_true = _across_the_view(0.075)
    assert -30.0 < _left_end_u(pipe, T_true) < -20.0
    evidence = _evidence(pipe, T_true)
    T = T_true @ make_T(np.eye(3), [0.0, 0.0, 0.05])  # 5 cm along the axis: the end back in the image
    assert 10.0 < _left_end_u(pipe, T) < 20.0
    contour, rim = _end_points(LEFT, pipe, T)
    assert len(rim) >= 3
    for step_px in (4.0, 2.0, 1.0):
        lines = _lines(LEFT, T, contour, evidence["left"], step_px)
        assert len(lines.index) > 100 and not np.isin(rim, lines.index).any()
        only_rim = contour.subset(rim)
        equations = LEFT.equations(T, Measurements(evidence), Iteration(step_px, {"left": only_rim}))
        assert equations.count == 0 and not equations.H.any() and not equations.g.any()


def test_an_edge_seen_just_inside_the_border_still_counts(pipe):
    """The end's centre 38 px inside the image, its rim 15 px: the coarse lines reach off it (40 px each way), yet the edge lies in view.

    They are kept (M3T's rule, dropping every line that leaves the image, loses them, and the start 3 cm
    along the axis towards the border then ends 43 mm off), and the start comes back to within a centimetre."""
    T_true = _across_the_view(0.15)
    assert 30.0 < _left_end_u(pipe, T_true) < 45.0
    evidence = _evidence(pipe, T_true)
    contour, rim = _end_points(LEFT, pipe, T_true)
    for step_px in (4.0, 1.0):
        assert np.isin(rim, _lines(LEFT, T_true, contour, evidence["left"], step_px).index).all()
    start = T_true @ make_T(np.eye(3), [0.0, 0.0, -0.03])  # the end 24 px nearer the border
    refined = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED).refine(start, Measurements(evidence))
    assert np.linalg.norm(refined.T_rect_obj[:3, 3] - T_true[:3, 3]) < 0.01


def test_the_axis_variance_grows_as_the_ends_leave_the_image(pipe):
    """The refined covariance's standard deviation along the pipe's axis: millimetres while an end is in view, a
    metre (unconstrained) once both are off the image."""
    axis_sd = []
    for x in (0.15, 0.05):  # the left end's centre 38 px inside, then 44 px off the image; the right end is off it in both
        T = _across_the_view(x)
        refined = Optimizer(pipe, PROJECTIONS, RIG.size, UNBIASED).refine(T, Measurements(_evidence(pipe, T)))
        cov = covariance_cam(refined.equations.H, T[:3, :3], 1.0, pipe.symmetry_axes)
        axis = T[:3, :3] @ pipe.symmetry_axes[0]
        axis_sd.append(float(np.sqrt(axis @ cov[:3, :3] @ axis)))
    assert axis_sd[0] < 0.005 and axis_sd[1] > 0.5
