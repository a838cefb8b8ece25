"""Detection from nothing: find the object in both images and a pose the refinement locks onto.

The network's object probability over each whole rectified image gives the object's largest blob
in the left image (arm pixels removed). The column shift at which that blob best overlaps the right
image's object pixels, along the same rows, is its disparity, hence the depth. (Not the offset of the
two images' largest blobs: the right one may be another thing, or the object cut by the image border.)
The network then takes a closer look at the blob's region in each image (the right one shifted by that
disparity), which it reads far better than a whole image, and everything after reads that evidence:
the blob and its disparity again, then the left blob's centroid ray at that depth places the object's
centre.
The left blob's principal direction fixes the image direction of the model's longest axis, which
leaves its sign, its tilt towards the camera and the roll about it: each combination is one
start, drawn and scored by its silhouettes; the best starts are refined briefly from coarse to fine,
and the one whose silhouette best matches the evidence in both images wins (its IoU is the detection
score). Given the stereo of the hypotheses' region, a hypothesis the stereo clearly contradicts
scores less (its IoU times its agreement with the stereo, relative to a level of agreement that
counts in full): in haze a wrongly tilted body can match both outlines about as well, but not the
depth. The grid of signs and tilts holds each hypothesis's near-ambiguous twins (its axis end over
end: the other sign; tilted the other way in depth: the mirrored tilt), and the few best distinct
hypotheses after the coarse refinement are refined in full, stereo included, before the scores
decide; the detection keeps the losers as its rivals, so the tracker knows how decisive it was
(`hypotheses.py`). When that score is too low, the same is tried on the evidence's confident core
(a higher probability level), which separates the object from a weaker bleed of probability around
it; the detection names the level it was found at so that the tracker judges it in the same
evidence.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import make_T, rotation_about_axis, spread_rotations
from maris_vision.perception.body import Body
from maris_vision.perception.evidence import CoreEvidence, Evidence, EvidenceImage, raise_level
from maris_vision.perception.hypotheses import Hypothesis, PoseDistance, decisiveness, ranked
from maris_vision.perception.modalities.base import Measurements
from maris_vision.perception.modalities.depth import DepthModality
from maris_vision.perception.optimizer import Optimizer, Refinement, Schedule
from maris_vision.perception.quality import weaker_iou
from maris_vision.perception.roi import clip_roi
from maris_vision.perception.roi_stereo import DisparityImage
from maris_vision.perception.shading import Shading
from maris_vision.perception.view import FrameView

MIN_CLOSER_SIDE_PX = 16  # a closer look's region narrower or lower than this (cut by the border) is not looked at


@dataclass(frozen=True)
class DetectorParams:
    """Blob and hypothesis settings."""

    min_area_px: int = 120
    tilts_deg: tuple[float, ...] = (-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0)
    rolls: int = 8  # rolls about the long axis tried for a body that is not symmetric about it
    # Starts spread evenly over all orientations, added for a body not symmetric about its long axis: a compact,
    # irregular body's long axis need not project along its blob's direction, and the grid about that direction
    # then holds no start near its pose (docs/decisions.md: "Starts over all orientations").
    spread_starts: int = 200
    # The starts (the grid of signs x tilts x rolls and the spread starts) are scored as drawn, and only the `coarse_keep` best are refined
    # briefly, on the outline alone, with fewer contour points than a full refinement: a denser grid, drawn,
    # finds more poses than a sparse one refined throughout, and costs less (docs/decisions.md: "Detection grid").
    coarse_keep: int = 20
    drawn_scale: int = 2  # the starts' silhouettes are drawn this many times coarser than the image
    coarse: Schedule = Schedule(steps_px=(8.0, 4.0, 2.0, 2.0), contour_points=100)
    depth_range_m: tuple[float, float] = (0.25, 5.0)
    # Object-probability levels tried in turn. At 0.5 a bleed of weaker probability over the lit
    # seabed can merge with the object's blob (turbid water, moving light); at 0.85 or 0.95 only the core is left.
    levels: tuple[float, ...] = (0.5, 0.85, 0.95)
    # The closer look's right-image region: the left one shifted by the blob's disparity, widened by this share of
    # its width each side (the disparity from the whole image's evidence may be off by that much).
    closer_slack: float = 0.25
    same_blob_ratio: float = 0.8  # a higher level whose blobs keep this share of the area adds nothing new
    agreement_sigma_px: float = 3.0  # disparity residual scale of the stereo agreement (about the matcher's bias in haze)
    # Stereo agreement from which a hypothesis's IoU counts in full; below it, the score falls in
    # proportion. Stereo vetoes poses it clearly contradicts, but it cannot tell a vessel upright from
    # upside down (the front surfaces nearly coincide), so it must not outvote the outline there
    # (docs/decisions.md: "Detection score").
    agreement_full: float = 0.5
    # Competing hypotheses (docs/decisions.md: "Competing hypotheses"): how many distinct ones are refined in
    # full and scored, what sets two apart (the largest move of the body's hull, symmetries discounted, as a
    # share of its diameter), and the score gap from which the best counts as decided.
    keep: int = 3
    distinct_share: float = 0.1
    tie_margin: float = 0.05
    # Hypotheses compared with each other lose this much score per unit of shading fit they explain less than the
    # best-shaded one (`shading.py`; docs/decisions.md: "Shading tells twins apart"). 0: shading not used.
    shading_weight: float = 0.1


@dataclass(frozen=True)
class Detection:
    """The refined pose found from nothing, its score, the distinct hypotheses it beat (best first) and the
    evidence (level) it was found in, to judge it by."""

    refinement: Refinement
    evidence: Evidence
    score: float
    rivals: tuple[Hypothesis, ...]
    tie_margin: float

    @property
    def decisiveness(self) -> float:
        """In [0, 1]: how clearly it beat its best rival (0: a tie, 1: by the tie margin or more)."""
        return decisiveness(self.score, self.rivals[0].score if self.rivals else None, self.tie_margin)


@dataclass(frozen=True)
class Blob:
    """A connected region of likely object pixels: its area, centroid, principal direction and its pixels
    (1 inside) within its bounding box (x0, y0, x1, y1; the ends exclusive)."""

    area: int
    centroid: NDArray[np.float64]
    direction: NDArray[np.float64]
    box: tuple[int, int, int, int]
    mask: NDArray[np.uint8]


class Detector:
    """Initial poses of `body` from the whole-image evidence of both rectified cameras (and the stereo, with `depth`)."""

    def __init__(self, body: Body, optimizer: Optimizer, evidence: Evidence, depth: DepthModality | None = None,
                 params: DetectorParams = DetectorParams()):  # fmt: skip
        """`depth`: the depth modality whose stereo agreement scores hypotheses (None: the outline alone)."""
        self.body, self.optimizer, self.evidence, self.depth, self.params = body, optimizer, evidence, depth, params
        self.shading = Shading(body, optimizer.projections)
        self._long_axis, self._second_axis = body.principal_axes[0], body.principal_axes[1]
        self._symmetric_about_long = any(abs(a @ self._long_axis) > 0.95 for a in body.symmetry_axes)
        self._distance = PoseDistance(body)

    def distinct(self, T_a: NDArray[np.float64], T_b: NDArray[np.float64]) -> bool:
        """Whether two poses are different hypotheses (not one pose, up to the body's symmetries and a small offset)."""
        return self._distance(T_a, T_b) > self.params.distinct_share * self.body.diameter_m

    def detections(self, view: FrameView) -> Iterator[Detection]:
        """The best refined hypothesis at each evidence level in turn (lazily: the caller stops at one it accepts).

        With the view's stereo (and a depth modality), hypotheses are also scored by depth."""
        masks = view.masks
        probability = {side: self.evidence.probability(side, image, None) for side, image in view.rectified.items()}
        first_area: dict[str, int] = {}
        for level in self.params.levels:
            evidence = {side: self._evidence_image(p, level, masks, side) for side, p in probability.items()}
            blobs = {side: largest_blob(ev.probability > 0.5, self.params.min_area_px, ev.masked > 0) for side, ev in evidence.items()}
            if blobs["left"] is None or blobs["right"] is None:
                return  # a higher level only shrinks the blobs
            if first_area and all(blobs[s].area > self.params.same_blob_ratio * first_area[s] for s in blobs):
                continue  # the core is the whole blob: nothing new to try at this level
            first_area = first_area or {s: b.area for s, b in blobs.items()}
            closer = self._closer_look(probability, evidence, blobs["left"], view, level)
            if closer is None:
                continue  # no disparity lays the blob over the right image's object pixels: no hypotheses
            hypotheses = self._hypotheses(*closer, view)
            if not hypotheses:
                continue
            best, *rivals = hypotheses
            level_evidence = self.evidence if level == 0.5 else CoreEvidence(self.evidence, level)
            yield Detection(best.refinement, level_evidence, best.score, tuple(rivals), self.params.tie_margin)

    def _evidence_image(self, probability: NDArray[np.float32], level: float, masks: dict[str, NDArray[np.bool_]] | None,
                        side: str) -> EvidenceImage:  # fmt: skip
        """One camera's whole-image evidence at an object-probability level, the arm masked."""
        w, h = self.optimizer.size
        return EvidenceImage.of(raise_level(probability, level), (0, 0, w, h), None if masks is None else masks[side], self.evidence.edge_bias_px)

    def _closer_look(self, probability: dict[str, NDArray[np.float32]], evidence: dict[str, EvidenceImage], blob: Blob,
                     view: FrameView, level: float) -> tuple[dict[str, EvidenceImage], Blob] | None:  # fmt: skip
        """The evidence with the network's own look at the blob's region in each camera, and the left blob in it.

        The network reads a whole image far worse than a region around the object, the input a tracked frame
        gives it (docs/decisions.md: "A closer look at the blob"): in the left image the blob's box grown as a
        tracked ROI is, in the right image that box shifted by the blob's disparity and widened by
        `closer_slack` of its width each side. Outside them the whole image's evidence stays. The blob is the
        region of the closer look that overlaps the first blob most; when it finds no such region, the whole
        image's evidence and blob are kept. None without a disparity: nothing to look at in the right image."""
        matched = self._blob_disparity(blob, evidence["right"])
        if matched is None:
            return None
        x0, y0, x1, y1 = view.geometry.around(np.array(blob.box[:2], float), np.array(blob.box[2:], float))
        slack = self.params.closer_slack * (x1 - x0)
        w, h = self.optimizer.size
        rois = {"left": (x0, y0, x1, y1),
                "right": clip_roi((int(np.floor(x0 - matched[0] - slack)), y0, int(np.ceil(x1 - matched[0] + slack)), y1), w, h)}  # fmt: skip
        closer = {}
        for side, roi in rois.items():
            p = probability[side].copy()
            rx0, ry0, rx1, ry1 = roi
            if min(rx1 - rx0, ry1 - ry0) >= MIN_CLOSER_SIDE_PX:  # a sliver the border leaves would be stretched to noise
                p[ry0:ry1, rx0:rx1] = view.probability(side, roi, self.evidence)
            closer[side] = self._evidence_image(p, level, view.masks, side)
        found = overlapping_blob(closer["left"].probability > 0.5, blob, self.params.min_area_px, closer["left"].masked > 0)
        return (closer, found) if found is not None else (evidence, blob)

    def _blob_disparity(self, blob: Blob, right: EvidenceImage) -> tuple[float, float] | None:
        """`blob_disparity` of the left blob against the right camera's evidence over the detector's depth range."""
        focal_baseline = -self.optimizer.projections["right"][0, 3]
        near, far = self.params.depth_range_m
        return blob_disparity(blob, right.probability > 0.5, right.masked == 0, (focal_baseline / far, focal_baseline / near))

    def _hypotheses(self, evidence: dict[str, EvidenceImage], blob: Blob, view: FrameView) -> list[Hypothesis]:
        """Place the body from the left blob's disparity and direction, refine every orientation hypothesis briefly,
        then the few best distinct ones in full: those, best first.

        Empty when no disparity of the depth range lays the blob over the right image's object pixels, or every
        hypothesis puts part of the body at or behind the camera.
        """
        P = self.optimizer.projections["left"]
        f, cx, cy = P[0, 0], P[0, 2], P[1, 2]
        focal_baseline = -self.optimizer.projections["right"][0, 3]
        # However poorly the blob matches (the arm or the haze may hide it in the right image), its best shift is
        # the best guess of the depth there is: refusing poor matches lost more good detections than wrong
        # ones it saved (docs/decisions.md: "Blob disparity"). No shift overlapping at all is no guess.
        matched = self._blob_disparity(blob, evidence["right"])
        if matched is None:
            return []
        depth = focal_baseline / matched[0]
        u, v = blob.centroid
        ray = np.array([(u - cx) / f, (v - cy) / f, 1.0])
        centre = ray * depth
        rotations = self._orientations(ray / np.linalg.norm(ray), blob.direction)
        starts = [make_T(R, centre - R @ self.body.centre) for R in rotations]
        # A tilt that puts part of the body at or behind the camera is no hypothesis.
        starts = [T for T in starts if not self.optimizer.too_near_camera(T)]
        if len(starts) > self.params.coarse_keep:
            drawn = self._drawn_scores(starts, evidence)
            starts = [starts[i] for i in np.argsort(-drawn, kind="stable")[: self.params.coarse_keep]]
        outline_only = Measurements(evidence)
        coarse = [self.optimizer.refine(T, outline_only, self.params.coarse) for T in starts]
        if not coarse:
            return []
        disparity = None if self.depth is None else view.disparity_of_poses([r.T_rect_obj for r in coarse], evidence)
        scored = self._shaded([Hypothesis(r, self._score(r.T_rect_obj, r.silhouettes, evidence, disparity)) for r in coarse], view)
        measurements = Measurements(evidence, disparity)
        refined = []
        for h in ranked(scored, self.params.keep, self.distinct):
            r = self.optimizer.refine(h.refinement.T_rect_obj, measurements)
            refined.append(Hypothesis(r, self.score(r.T_rect_obj, evidence, disparity)))
        return ranked(self._shaded(refined, view), self.params.keep, self.distinct)

    def compare(self, poses: list[NDArray[np.float64]], view: FrameView, providers: tuple[Evidence, ...]) -> NDArray[np.float64]:
        """The scores of poses compared with each other: each scored in one evidence image and one stereo covering them
        all, so that none gains from its own region of interest, on each of `providers` (the worse counting), then `shaded`."""
        rois = view.geometry.covering(poses)
        scores = np.full(len(poses), np.inf)
        for provider in dict.fromkeys(providers):
            shared = view.evidence(rois, provider)
            disparity = view.disparity_of_poses(poses, shared)
            scores = np.minimum(scores, [self.score(T, shared, disparity) for T in poses])
        return self.shaded(poses, scores, view)

    def shaded(self, poses: list[NDArray[np.float64]], scores: NDArray[np.float64], view: FrameView) -> NDArray[np.float64]:
        """The scores of poses compared with each other, each lowered by `shading_weight` times how much less of the
        shading it explains than the best-shaded pose among them (unchanged for a body whose shading is not informative)."""
        if self.params.shading_weight == 0.0 or len(poses) < 2 or not self.shading.informative:
            return np.asarray(scores, float)
        explained = np.array([self.shading.explained(T, view) for T in poses])
        return np.asarray(scores, float) - self.params.shading_weight * (explained.max() - explained)

    def _shaded(self, hypotheses: list[Hypothesis], view: FrameView) -> list[Hypothesis]:
        scores = self.shaded([h.refinement.T_rect_obj for h in hypotheses], np.array([h.score for h in hypotheses]), view)
        return [Hypothesis(h.refinement, float(score)) for h, score in zip(hypotheses, scores)]

    def score(self, T_rect_obj: NDArray[np.float64], evidence: dict[str, EvidenceImage], disparity: DisparityImage | None) -> float:
        """A pose's detection score in this evidence and stereo: the measure hypotheses compete by, its outline drawn at the pose."""
        silhouettes = {side: self.body.silhouette(T_rect_obj, P, self.optimizer.size) for side, P in self.optimizer.projections.items()}
        return self._score(T_rect_obj, silhouettes, evidence, disparity)

    def _drawn_scores(self, starts: list[NDArray[np.float64]], evidence: dict[str, EvidenceImage]) -> NDArray[np.float64]:
        """Each start's silhouette IoU (the worse camera's) in whole-image evidence, drawn `drawn_scale` times coarser:
        enough to rank starts that differ by whole grid steps, at a fraction of the pixels."""
        k = self.params.drawn_scale
        w, h = self.optimizer.size
        size = (w // k, h // k)
        # u_coarse = (u + 0.5) / k - 0.5: pixel centres map onto pixel centres.
        to_coarse = np.array([[1 / k, 0, (1 / k - 1) / 2], [0, 1 / k, (1 / k - 1) / 2], [0, 0, 1]])
        projections = {side: to_coarse @ P for side, P in self.optimizer.projections.items()}
        coarse = {}
        for side, ev in evidence.items():
            probability = cv2.resize(ev.probability, size, interpolation=cv2.INTER_AREA)
            hidden = cv2.resize(ev.masked, size, interpolation=cv2.INTER_AREA) > 0.5
            coarse[side] = EvidenceImage.of(probability, (0, 0, *size), hidden)
        return np.array([self._score(T, {side: self.body.silhouette(T, P, size) for side, P in projections.items()}, coarse, None) for T in starts])

    def _score(self, T_rect_obj: NDArray[np.float64], silhouettes: dict[str, NDArray[np.uint8]], evidence: dict[str, EvidenceImage],
               disparity: DisparityImage | None) -> float:  # fmt: skip
        """The silhouettes' IoU (the worse camera's), scaled down where the stereo clearly contradicts the pose."""
        iou = weaker_iou(silhouettes, evidence)
        if disparity is None or self.depth is None:
            return iou
        agreement = self.depth.agreement(T_rect_obj, disparity, self.params.agreement_sigma_px)
        return iou * min(1.0, agreement / self.params.agreement_full)

    def _orientations(self, ray: NDArray[np.float64], image_direction: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """Rotations that lay the model's long axis along the blob's image direction, per sign, tilt and roll; then the
        spread starts, if any."""
        lifted = np.array([image_direction[0], image_direction[1], 0.0])
        axis_cam = lifted - (lifted @ ray) * ray
        axis_cam /= np.linalg.norm(axis_cam)
        side_cam = np.cross(ray, axis_cam)
        rolls = [0.0] if self._symmetric_about_long else list(np.arange(self.params.rolls) * 2 * np.pi / self.params.rolls)
        rotations = []
        for sign in (1.0, -1.0):
            for tilt in np.deg2rad(self.params.tilts_deg):
                long_cam = rotation_about_axis(side_cam, tilt) @ (sign * axis_cam)
                for roll in rolls:
                    rotations.append(rotation_about_axis(long_cam, roll) @ _align(self._long_axis, self._second_axis, long_cam, -ray))
        if not self._symmetric_about_long:
            rotations += list(_spread_rotations(self.params.spread_starts))
        return rotations


@functools.cache
def _spread_rotations(n: int) -> NDArray[np.float64]:
    """`geometry.spread_rotations(n)`, computed once per setting and shared by every detection: read-only."""
    rotations = spread_rotations(n)
    rotations.setflags(write=False)
    return rotations


def _align(a_obj: NDArray, b_obj: NDArray, a_cam: NDArray, b_hint: NDArray) -> NDArray[np.float64]:
    """The rotation taking a_obj to a_cam and b_obj as close to b_hint as a_cam allows."""
    b_cam = b_hint - (b_hint @ a_cam) * a_cam
    b_cam /= np.linalg.norm(b_cam)
    obj = np.stack([a_obj, b_obj, np.cross(a_obj, b_obj)], axis=1)
    cam = np.stack([a_cam, b_cam, np.cross(a_cam, b_cam)], axis=1)
    return cam @ obj.T


def largest_blob(mask: NDArray[np.bool_], min_area_px: int, hidden: NDArray[np.bool_] | None = None) -> Blob | None:
    """The connected region of `mask` with the most pixels, with its centroid and principal direction, if big enough.

    Pixels `hidden` (the arm's mask) connect what they separate: an object the arm crosses is one region, not two."""
    count, labels = _regions(mask, hidden)
    if count < 2:
        return None
    areas = np.bincount(labels[mask], minlength=count)
    k = 1 + int(np.argmax(areas[1:]))
    return _blob(labels, mask, k) if areas[k] >= min_area_px else None


def overlapping_blob(mask: NDArray[np.bool_], blob: Blob, min_area_px: int, hidden: NDArray[np.bool_] | None = None) -> Blob | None:
    """The connected region of `mask` (joined by `hidden` as in `largest_blob`) that shares the most pixels with
    `blob`, if big enough; None when none shares any."""
    count, labels = _regions(mask, hidden)
    x0, y0, x1, y1 = blob.box
    shared = labels[y0:y1, x0:x1][(blob.mask > 0) & mask[y0:y1, x0:x1]]
    overlaps = np.bincount(shared, minlength=count)
    overlaps[0] = 0
    k = int(np.argmax(overlaps))
    if overlaps[k] == 0:
        return None
    found = _blob(labels, mask, k)
    return found if found.area >= min_area_px else None


def _regions(mask: NDArray[np.bool_], hidden: NDArray[np.bool_] | None) -> tuple[int, NDArray[np.int32]]:
    """The connected regions (8-connected, label 0 the rest) of `mask` with the `hidden` pixels joining them."""
    joined = mask if hidden is None else mask | hidden
    return cv2.connectedComponents(joined.astype(np.uint8), connectivity=8)


def _blob(labels: NDArray[np.int32], mask: NDArray[np.bool_], k: int) -> Blob:
    """Region `k`'s pixels of `mask` as a blob."""
    ys, xs = np.nonzero((labels == k) & mask)
    x0, y0, x1, y1 = int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1
    inside = np.zeros((y1 - y0, x1 - x0), np.uint8)
    inside[ys - y0, xs - x0] = 1
    pts = np.stack([xs, ys], axis=1).astype(float)
    centroid = pts.mean(axis=0)
    _, _, axes = np.linalg.svd(pts - centroid, full_matrices=False)
    return Blob(len(xs), centroid, axes[0], (x0, y0, x1, y1), inside)


def blob_disparity(blob: Blob, right: NDArray[np.bool_], seen: NDArray[np.bool_], span_px: tuple[float, float],
                   margin_px: int = 8) -> tuple[float, float] | None:  # fmt: skip
    """The disparity (px, sub-pixel) within `span_px` at which the left image's `blob`, shifted left along its rows,
    best overlaps the right image's object pixels `right` where they are `seen`, and that overlap as an IoU (1:
    the same pixels); None when the span holds no whole pixel or no shift overlaps at all.

    The IoU counts only the blob's pixels that land on `seen` pixels of the right image (not masked, not
    beyond its border), so a blob the arm or the border cuts there still finds its match; and it counts the
    right image's seen object pixels over the blob's rows and columns widened by `margin_px` each side, so a
    shift that leaves part of the matching blob just outside the blob's box loses."""
    x0, y0, x1, y1 = blob.box
    lo, hi = int(np.ceil(span_px[0])), int(np.floor(span_px[1]))
    if hi < lo:
        return None
    # Right-image columns x0 - hi - margin .. x1 - lo + margin, zero (not seen) beyond the image. Entry i of each
    # matchTemplate output is disparity d = hi - i: the blob's box starting at right column x0 - d, strip column i + margin.
    first, last = x0 - hi - margin_px, x1 - lo + margin_px
    strips = np.zeros((2, y1 - y0, last - first), np.float32)
    a, b = max(first, 0), min(last, right.shape[1])
    if b > a:
        strips[0, :, a - first : b - first] = right[y0:y1, a:b] & seen[y0:y1, a:b]
        strips[1, :, a - first : b - first] = seen[y0:y1, a:b]
    template = blob.mask.astype(np.float32)
    inner = slice(margin_px, strips.shape[2] - margin_px)
    # Both are pixel counts; matchTemplate correlates by FFT, whose round-off would otherwise make an empty
    # union (the blob wholly unseen, nothing near it) a ratio of noise.
    overlap = np.rint(cv2.matchTemplate(strips[0, :, inner], template, cv2.TM_CCORR)[0])
    blob_seen = np.rint(cv2.matchTemplate(strips[1, :, inner], template, cv2.TM_CCORR)[0])
    right_cum = np.concatenate([[0.0], np.cumsum(strips[0].sum(axis=0))])
    start = np.arange(len(overlap))
    right_near = right_cum[start + (x1 - x0) + 2 * margin_px] - right_cum[start]
    union = blob_seen + right_near - overlap
    iou = np.where(union > 0, overlap / np.maximum(union, 1e-9), 0.0)
    i = int(np.argmax(iou))
    if iou[i] == 0:
        return None
    step = 0.0
    if 0 < i < len(iou) - 1:  # a parabola through the peak and its neighbours
        before, peak, after = iou[i - 1], iou[i], iou[i + 1]
        curvature = before - 2 * peak + after
        step = 0.5 * (before - after) / curvature if curvature < 0 else 0.0
    return float(hi - (i + step)), float(iou[i])
