"""Detection from nothing: the object's blob locks the refinement; a bleed of weaker probability is cut off at a higher level."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import procedural_name
from maris_vision.paths import DEFAULT_RIG
from maris_vision.perception.body import Body
from maris_vision.perception.detector import Detector, DetectorParams, blob_disparity, largest_blob, overlapping_blob
from maris_vision.perception.evidence import CoreEvidence, Evidence, EvidenceImage, raise_level
from maris_vision.perception.modalities.depth import DepthModality
from maris_vision.perception.modalities.region import RegionParams, region_modalities
from maris_vision.perception.optimizer import Optimizer
from maris_vision.perception.quality import silhouette_iou, weaker_iou
from maris_vision.perception.roi import RoiGeometry
from maris_vision.perception.view import FrameView
from maris_vision.rig import StereoRig

RIG = StereoRig.load(DEFAULT_RIG)
PROJECTIONS = {"left": RIG.P1, "right": RIG.P2}
# The pipe lying on the seabed 1.7 m ahead, seen from above and in front.
T_TRUE = make_T(rotation_about_axis([1.0, 0.0, 0.0], -0.6) @ rotation_about_axis([0.0, 1.0, 0.0], np.pi / 2 + 0.25), [0.05, 0.05, 1.7])


class PaintedEvidence(Evidence):
    """Fixed probability images: the true silhouette at 0.97 and, with a bleed, a block of 0.7 below it; with a
    distractor, a larger block of 0.97 in the right image only (something else the network calls object)."""

    def __init__(self, body: Body, bleed: bool, distractor: bool = False):
        self.images = {}
        for side, P in PROJECTIONS.items():
            sil = body.coverage(T_TRUE, P, RIG.size) >= 0.5
            prob = np.where(sil, 0.97, 0.03).astype(np.float32)
            if bleed:
                ys, xs = np.nonzero(sil)
                block = np.zeros_like(sil)
                block[ys.max() - 5 : ys.max() + 90, xs.min() + 40 : xs.max() - 40] = True
                prob[block & ~sil] = 0.7
            if distractor and side == "right":
                prob[:120, 420:] = 0.97
            self.images[side] = prob

    def probability(self, side, rgb, roi=None):
        x0, y0, x1, y1 = roi or (0, 0, *RIG.size)
        return self.images[side][y0:y1, x0:x1]


class BlurryWholeImage(PaintedEvidence):
    """The network's two readings of an image: a region around the object exact, the whole image with every other
    8 x 8 block of the object read as background (as it reads a wheel's spokes, at the whole image's coarser scale)."""

    def __init__(self, body: Body):
        super().__init__(body, bleed=False)
        ys, xs = np.mgrid[: RIG.size[1], : RIG.size[0]]
        holes = ((ys // 8 + xs // 8) % 2 == 0) & (ys > 0)
        self.whole = {side: np.where(holes, 0.03, image).astype(np.float32) for side, image in self.images.items()}
        self.asked = []

    def probability(self, side, rgb, roi=None):
        if roi is None:
            return self.whole[side]
        self.asked.append((side, roi))
        return super().probability(side, rgb, roi)


@pytest.fixture(scope="module")
def pipe() -> Body:
    return Body(load_object("pipe_orange"))


class GivenStereo(FrameView):
    """A frame view whose stereo is given: one disparity image for any poses (and it counts how many it was asked for)."""

    def __init__(self, disparity):
        blank = {side: np.zeros((RIG.size[1], RIG.size[0], 3), np.uint8) for side in PROJECTIONS}
        super().__init__(blank, None, RoiGeometry(None, PROJECTIONS, RIG.size, 0.25, 12), None)
        self.given, self.asked = disparity, []

    def disparity_of_poses(self, poses, evidence):
        self.asked.append(len(poses))
        return self.given


def _detections(body: Body, bleed: bool, levels: tuple[float, ...], disparity=None, distractor: bool = False, evidence=None,
                closer_slack: float = DetectorParams.closer_slack):  # fmt: skip
    evidence = evidence or PaintedEvidence(body, bleed, distractor)
    modalities = region_modalities(PROJECTIONS, RIG.size, RegionParams(edge_bias_px=0.0))
    depth = DepthModality(body, RIG.P1, RIG.baseline_m) if disparity is not None else None
    optimizer = Optimizer(body, PROJECTIONS, RIG.size, modalities + ([depth] if depth else []))
    detector = Detector(body, optimizer, evidence, depth, DetectorParams(levels=levels, closer_slack=closer_slack))
    view = GivenStereo(disparity)
    return list(detector.detections(view)), view


def test_raise_level_maps_the_level_to_one_half():
    p = np.array([0.0, 0.425, 0.85, 0.925, 1.0], np.float32)
    np.testing.assert_allclose(raise_level(p, 0.85), [0.0, 0.25, 0.5, 0.75, 1.0], atol=1e-6)
    np.testing.assert_allclose(raise_level(p, 0.5), p, atol=1e-6)
    with pytest.raises(ValueError, match="level"):
        CoreEvidence(PaintedEvidence.__new__(PaintedEvidence), 1.0)


def test_a_clean_blob_is_found_at_the_first_level_and_higher_levels_add_nothing(pipe):
    found, _ = _detections(pipe, bleed=False, levels=(0.5, 0.85))
    assert len(found) == 1  # the core is the whole blob
    assert np.linalg.norm(found[0].refinement.T_rect_obj[:3, 3] - T_TRUE[:3, 3]) < 0.02


def test_a_bleed_merged_with_the_blob_is_cut_off_at_a_higher_level(pipe):
    (base, core), _ = _detections(pipe, bleed=True, levels=(0.5, 0.85))
    assert isinstance(core.evidence, CoreEvidence) and core.evidence.level == 0.85
    errors = [np.linalg.norm(d.refinement.T_rect_obj[:3, 3] - T_TRUE[:3, 3]) for d in (base, core)]
    assert errors[1] < 0.02 < errors[0]
    full = (0, 0, *RIG.size)
    judged = EvidenceImage.of(core.evidence.probability("left", None, full), full, None)
    assert silhouette_iou(core.refinement.contours["left"].silhouette, judged) > 0.8


def test_with_stereo_the_detection_is_scored_and_refined_by_depth_too(pipe, true_disparity):
    (found,), view = _detections(pipe, bleed=False, levels=(0.5,), disparity=true_disparity(pipe, T_TRUE))
    assert view.asked == [14]  # one disparity image for all the hypotheses: 2 signs x 7 tilts (no rolls: the pipe spins freely)
    # With exact evidence the outline alone ends 9.7 mm off at 1.7 m; stereo must not pull it away
    # (which hypothesis it picks matters in haze, where outlines fit wrong tilts: `maris eval`).
    assert np.linalg.norm(found.refinement.T_rect_obj[:3, 3] - T_TRUE[:3, 3]) < 0.0095


def test_starts_are_ranked_by_their_silhouettes_drawn_coarser_as_at_full_resolution(pipe):
    painted = PaintedEvidence(pipe, bleed=False)
    full = (0, 0, *RIG.size)
    evidence = {side: EvidenceImage.of(image, full, None) for side, image in painted.images.items()}
    optimizer = Optimizer(pipe, PROJECTIONS, RIG.size, region_modalities(PROJECTIONS, RIG.size))
    detector = Detector(pipe, optimizer, painted)
    # The truth and turns off it by about one grid step (20 deg), about axes across the pipe's (its spin is no turn).
    turns = [(np.array([1.0, 0.0, 0.0]), 0.0), (np.array([1.0, 0.0, 0.0]), 0.35), (np.array([0.0, 1.0, 0.0]), 0.35), (np.array([1.0, 1.0, 0.0]), 0.35)]
    starts = [T_TRUE @ make_T(rotation_about_axis(axis, angle), np.zeros(3)) for axis, angle in turns]
    drawn = detector._drawn_scores(starts, evidence)
    at_full = np.array([detector.score(T, evidence, None) for T in starts])
    assert drawn[0] > 0.85 and list(np.argsort(-drawn)) == list(np.argsort(-at_full)) == [0, 2, 1, 3]


def _boxes(*boxes: tuple[int, int, int, int]) -> np.ndarray:
    """A 200 x 300 image, True inside each box (x0, y0, x1, y1)."""
    image = np.zeros((200, 300), bool)
    for x0, y0, x1, y1 in boxes:
        image[y0:y1, x0:x1] = True
    return image


@pytest.mark.parametrize(
    "left, right, hidden, disparity",
    [
        # The blob 30 px to the left, and something larger on other rows: not the right image's largest blob.
        ((100, 50, 160, 80), [(70, 50, 130, 80), (0, 120, 300, 200)], None, 30.0),
        # 40 px to the left: two thirds of it are off the right image, which counts as not seen.
        ((10, 50, 70, 80), [(0, 50, 30, 80)], None, 40.0),
        # The arm's mask over the blob's middle in the right image.
        ((100, 50, 160, 80), [(70, 50, 90, 80), (120, 50, 130, 80)], (90, 0, 120, 200), 30.0),
    ],
    ids=["other-rows", "border", "arm"],
)
def test_a_blob_is_matched_where_the_right_image_shows_it(left, right, hidden, disparity):
    seen = ~_boxes(hidden) if hidden else ~_boxes()
    d, match = blob_disparity(largest_blob(_boxes(left), 10), _boxes(*right), seen, (5.0, 120.0))
    assert d == pytest.approx(disparity, abs=0.01) and match > 0.99


def test_a_blob_with_nothing_on_its_rows_has_no_disparity():
    blob, right = largest_blob(_boxes((100, 50, 160, 80)), 10), _boxes((0, 120, 300, 200))
    assert blob_disparity(blob, right, ~_boxes(), (5.0, 120.0)) is None
    assert blob_disparity(blob, _boxes((70, 50, 130, 80)), ~_boxes(), (5.2, 5.8)) is None  # no whole pixel in the span


def _iou_at(blob, right, seen, d: int, margin_px: int) -> float:
    """`blob_disparity`'s IoU at one whole disparity, pixel by pixel."""
    x0, y0, x1, y1 = blob.box
    ys, xs = np.nonzero(blob.mask)
    ys, cols = ys + y0, xs + x0 - d
    inside = (cols >= 0) & (cols < right.shape[1])
    on_seen = np.zeros(len(cols), bool)
    on_seen[inside] = seen[ys[inside], cols[inside]]
    overlap = np.count_nonzero(right[ys[on_seen], cols[on_seen]])
    a, b = max(x0 - d - margin_px, 0), min(x1 - d + margin_px, right.shape[1])
    near = np.count_nonzero((right & seen)[y0:y1, a:b]) if b > a else 0
    union = np.count_nonzero(on_seen) + near - overlap
    return overlap / union if union else 0.0


def test_the_disparity_is_the_best_overlap_over_the_whole_span_near_the_border():
    # The rig's span (0.25-5 m: about 14-275 px) for blobs on the left of the image, where most shifts put
    # the blob wholly beyond the right image's border (an empty union must not read as an overlap).
    rng = np.random.default_rng(5)
    span = (-RIG.P2[0, 3] / 5.0, -RIG.P2[0, 3] / 0.25)
    for _ in range(20):
        shift = int(rng.integers(20, 120))
        x0, y0 = int(rng.integers(max(shift - 40, 0), 200)), int(rng.integers(0, 400))  # at least a third of it in the right image
        left = np.zeros((480, 640), bool)
        left[y0 : y0 + 40, x0 : x0 + 60] = rng.random((40, 60)) < 0.8
        right = np.zeros_like(left)
        right[:, : 640 - shift] = left[:, shift:]
        seen = rng.random(left.shape) < 0.9
        blob = largest_blob(left, 10)
        found = blob_disparity(blob, right & seen, seen, span)
        brute = max(_iou_at(blob, right & seen, seen, d, 8) for d in range(int(np.ceil(span[0])), int(span[1]) + 1))
        assert found is not None and found[1] == pytest.approx(brute, abs=1e-6) and abs(found[0] - shift) < 0.5


def test_a_larger_blob_in_the_right_image_alone_does_not_misplace_the_detection(pipe):
    (found,), _ = _detections(pipe, bleed=False, levels=(0.5,), distractor=True)
    assert np.linalg.norm(found.refinement.T_rect_obj[:3, 3] - T_TRUE[:3, 3]) < 0.02


def test_the_arms_mask_joins_the_parts_of_the_object_it_separates():
    mask = np.zeros((200, 300), bool)
    mask[50:80, 100:140] = True
    mask[50:80, 160:190] = True  # the object's other side of the arm, the smaller part
    mask[150:190, 10:60] = True  # something else, larger than either part
    hidden = np.zeros_like(mask)
    hidden[:, 140:160] = True
    blob = largest_blob(mask, 10, hidden)
    assert blob.area == 30 * 70 and blob.box == (100, 50, 190, 80)
    assert largest_blob(mask, 10).box == (10, 150, 60, 190)  # without the mask: the other thing


def test_the_blob_is_looked_at_closer_where_the_whole_image_reads_it_poorly(pipe):
    evidence = BlurryWholeImage(pipe)
    full = (0, 0, *RIG.size)
    whole = {side: EvidenceImage.of(evidence.probability(side, None), full, None) for side in PROJECTIONS}
    true_silhouettes = {side: pipe.silhouette(T_TRUE, P, RIG.size) for side, P in PROJECTIONS.items()}
    assert weaker_iou(true_silhouettes, whole) < 0.6  # in the whole image's reading even the true pose would fail
    # No slack: the right image's region is the left one shifted by the blob's disparity, and must hold the object.
    (found,), view = _detections(pipe, bleed=False, levels=(0.5,), evidence=evidence, closer_slack=0.0)
    assert found.score > 0.9  # scored in the closer look's evidence: both regions read exactly
    assert np.linalg.norm(found.refinement.T_rect_obj[:3, 3] - T_TRUE[:3, 3]) < 0.02
    asked = dict(evidence.asked[:2])
    blob = largest_blob(whole["left"].probability > 0.5, DetectorParams.min_area_px)
    assert asked["left"] == view.geometry.around(np.array(blob.box[:2], float), np.array(blob.box[2:], float))
    true_right = RoiGeometry(pipe, PROJECTIONS, RIG.size, 0.25, 12).roi(T_TRUE, RIG.P2)
    assert abs(asked["right"][0] - true_right[0]) < 15 and abs(asked["right"][2] - true_right[2]) < 15


def test_the_closer_look_keeps_to_the_region_of_the_first_blob():
    mask = np.zeros((200, 300), bool)
    mask[50:80, 100:200] = True  # the object, as the closer look reads it
    mask[120:190, 10:90] = True  # something larger elsewhere that it never looked at
    first = largest_blob(np.pad(mask[40:90, 90:210], ((40, 110), (90, 90))), 10)  # the object as the whole image read it
    blob = overlapping_blob(mask, first, 10)
    assert blob.box == (100, 50, 200, 80) and largest_blob(mask, 10).box == (10, 120, 90, 190)
    assert overlapping_blob(mask, first, 5000) is None  # too small
    empty = np.zeros_like(mask)
    empty[:10, :10] = True
    assert overlapping_blob(empty, first, 10) is None  # nothing shares a pixel with it


def test_the_starts_come_near_every_orientation_of_a_compact_irregular_body():
    """A rock's longest axis need not project along its blob's direction, so the grid about that direction alone leaves
    orientations far from every start; with the spread starts each has one within 40 deg. The rock lies 1 m ahead at each
    of 200 orientations, its blob the silhouette drawn there (this rock is one the grid alone misses by up to 77 deg)."""
    body = Body(load_object(procedural_name("rock", 5)))
    optimizer = Optimizer(body, PROJECTIONS, RIG.size, region_modalities(PROJECTIONS, RIG.size))
    P = RIG.P1
    blobs = []
    for R in Rotation.random(200, random_state=5).as_matrix():
        silhouette = body.silhouette(make_T(R, np.array([0.0, 0.0, 1.0]) - R @ body.centre), P, RIG.size)
        blob = largest_blob(silhouette > 0, 1)
        ray = np.array([(blob.centroid[0] - P[0, 2]) / P[0, 0], (blob.centroid[1] - P[1, 2]) / P[1, 1], 1.0])
        blobs.append((R, ray / np.linalg.norm(ray), blob.direction))

    def farthest_deg(params: DetectorParams) -> float:
        detector = Detector(body, optimizer, None, None, params)
        worst = 0.0
        for R, ray, direction in blobs:
            starts = np.stack(detector._orientations(ray, direction))
            cosine = (np.einsum("ij,kij->k", R, starts).max() - 1.0) / 2.0  # of the angle to the nearest start
            worst = max(worst, float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))))
        return worst

    assert farthest_deg(DetectorParams(spread_starts=0)) > 60.0
    assert farthest_deg(DetectorParams()) < 40.0
