"""The model-based stereo pose tracker: rectify, mask the arm, gather evidence, refine, judge.

`Tracker.process(frame)` runs one stereo frame through the components (each configurable and
testable alone): rectification maps from the rig, the arm and hand mask from kinematics, the
object evidence (segmentation network, or colour histograms for the ablation), the detector when
there is no pose, the Gauss-Newton optimizer over both cameras, and the quality check that sets
the state (`searching` until a first lock, `tracking`, `lost` after repeated rejections) and a
confidence. While tracking, the prediction's orientation comes from a world-frame memory of the
resting object's (`OrientationMemory`), which holds it where the evidence barely constrains it.
A track that stays untrusted for several frames is re-checked by the detector, whose pose takes
over only when it fits clearly better.
Bad input never raises out of `process`: it yields a `lost` estimate with a reason and leaves the
tracker's state as it was.

Frames: internally the pose is T_rect_obj, in the rectified left frame (`R1 @` the left optical
frame); the estimate is reported as T_cam_left_obj in the optical frame.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import invert_T, make_T
from maris_vision.objects import ObjectModel
from maris_vision.perception.arm_mask import ArmMasker
from maris_vision.perception.body import Body, projection
from maris_vision.perception.detector import Detection, Detector, StereoOfPoses
from maris_vision.perception.evidence import Evidence, FusedEvidence, HistogramEvidence, Roi, SegnetEvidence, clip_roi
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.modalities.depth import DepthModality
from maris_vision.perception.modalities.region import UNINFORMATIVE, EvidenceImage
from maris_vision.perception.optimizer import Optimizer, OptimizerParams, Refinement
from maris_vision.perception.orientation_memory import OrientationMemory, OrientationMemoryParams
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.roi_stereo import DisparityImage, RoiStereo
from maris_vision.perception.quality import confidence_from_iou, covariance_cam, silhouette_iou, stability
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import UVMSModel

log = logging.getLogger(__name__)

STATES = ("searching", "tracking", "lost")


@dataclass(frozen=True)
class TrackerConfig:
    """Switches for the ablation and the tracker's thresholds."""

    arm_mask: bool = True
    segnet: bool = True  # False: colour histograms track (the network still initialises)
    fuse_histograms: bool = True  # the network's vote and colour histograms' combined
    preprocess: bool = False  # backscatter removal, white balance, CLAHE on the ROI: off, it measured worse (docs/benchmarks.md)
    depth: bool = True  # stereo depth on the ROI joins the region modality
    remember_orientation: bool = True  # predict the resting object's orientation from its world-frame memory
    roi_growth: float = 0.25  # ROI = predicted silhouette box grown by this share of its size...
    roi_pad_px: int = 12  # ...plus this many pixels
    accept_iou: float = 0.6  # below this in either camera the frame's estimate is rejected
    lost_after: int = 3  # consecutive rejected frames before the state is `lost`
    # After each run of this many frames in state `tracking` (rejected ones included) with a confidence
    # below `recheck_below`, the detector searches the whole frame, and its pose replaces the tracked
    # one if it scores at least `recheck_min_score` and `recheck_margin` more: a lock on a wrong pose
    # that the outline fits nearly as well (an amphora turned end over end in haze) is otherwise kept
    # for good. Both thresholds are strict because a detection's score alone often favours a wrong
    # pose over a good track: switching at any doubt (below 0.5 for 5 frames, no floor) cost 26 points
    # of coastal grasp-ready on the test split. The trigger is rare for the same reason, and for
    # speed: a re-check costs a detection and the scoring, 150-230 ms on this machine.
    recheck_after: int = 8
    recheck_below: float = 0.1
    recheck_min_score: float = 0.9
    recheck_margin: float = 0.05
    covariance_inflation: float = 4.0
    settle_frames: int = 3  # confidence ramps up over this many tracked frames after a detection
    optimizer: OptimizerParams = field(default_factory=OptimizerParams)
    orientation_memory: OrientationMemoryParams = field(default_factory=OrientationMemoryParams)


@dataclass(frozen=True)
class PoseEstimate:
    """The tracker's answer for one frame."""

    T_cam_left_obj: NDArray[np.float64] | None  # None until the object was found once
    covariance: NDArray[np.float64]  # 6x6, (x, y, z, rx, ry, rz) in cam_left, object origin
    state: str
    confidence: float
    timings_ms: dict[str, float]
    reason: str = ""  # why the estimate is not trusted, if it is not


class Tracker:
    """Tracks one object, given as a model (mesh), in a calibrated stereo rig on the UVMS."""

    def __init__(self, rig: StereoRig, model: ObjectModel, robot: UVMSModel | None = None,
                 config: TrackerConfig = TrackerConfig(), weights: str | None = None):  # fmt: skip
        """Prepare every component once: body, rectification maps, arm masker, evidence, optimizer, detector."""
        self.rig, self.config = rig, config
        self.robot = robot or UVMSModel()
        self.body = Body(model)
        self.size = rig.size
        self._maps = {side: rig.rectification_maps(side, cv2.CV_16SC2) for side in SIDES}
        self._T_rect_cam = make_T(rig.R1, np.zeros(3))
        self._fB = float(rig.P1[0, 0]) * rig.baseline_m  # focal length x baseline: disparity = fB / depth
        self.masker = ArmMasker(rig, self.robot) if config.arm_mask else None
        segnet = SegnetEvidence(weights)
        self.evidence: Evidence = (FusedEvidence(segnet) if config.fuse_histograms else segnet) if config.segnet else HistogramEvidence()
        self.preprocessor = Preprocessor() if config.preprocess else None
        depth = DepthModality(self.body, rig.P1, rig.baseline_m) if config.depth else None
        self.stereo = RoiStereo()
        self.optimizer = Optimizer(self.body, {"left": rig.P1, "right": rig.P2}, self.size, depth=depth, params=config.optimizer)
        self.detector = Detector(self.body, self.optimizer, segnet)
        self.orientation = (OrientationMemory(self.body.symmetry_axes, config.optimizer.translation_damping, config.orientation_memory)
                            if config.remember_orientation else None)  # fmt: skip
        self.reset()

    def reset(self) -> None:
        """Forget the object's pose: the next frame starts a search."""
        self.state = "searching"
        self._T_rect_obj: NDArray[np.float64] | None = None
        self._T_world_cam: NDArray[np.float64] | None = None  # navigation's camera pose at the latest frame
        self._last_stamp_ns: int | None = None
        self._rejections = 0
        self._doubtful = 0  # consecutive frames in state `tracking` with a confidence below recheck_below
        self._settled = 0  # consecutive tracked frames since the last detection, up to settle_frames
        self._covariance = np.diag([1.0] * 3 + [np.pi**2 / 3] * 3)
        self.evidence.reset()
        if self.orientation is not None:
            self.orientation.reset()

    def process(self, frame: LiveFrame) -> PoseEstimate:
        """One stereo frame in, one pose estimate out (never raises for bad data)."""
        try:
            return self._process(frame)
        except (cv2.error, np.linalg.LinAlgError, ValueError) as exc:  # degenerate data deep inside a component
            log.exception("frame failed")
            self._rejections += 1
            return self._estimate("lost", 0.0, {}, f"frame failed: {type(exc).__name__}: {str(exc).splitlines()[0]}")

    def _process(self, frame: LiveFrame) -> PoseEstimate:
        timings: dict[str, float] = {}
        clock = _Clock(timings)
        problem = self.input_problem(frame)
        if problem is not None:
            log.warning("frame rejected: %s", problem)
            return self._estimate("lost", 0.0, timings, problem)
        self._last_stamp_ns = int(frame.stamp_ns)
        T_world_cam = np.asarray(frame.T_world_vehicle_nav, float) @ self.rig.T_vehicle_cam_left
        camera_motion = None if self._T_world_cam is None else invert_T(T_world_cam) @ self._T_world_cam
        self._T_world_cam = T_world_cam
        searching = self._T_rect_obj is None or self.state == "lost" or (self.evidence.needs_pose and self.state != "tracking")
        if searching or camera_motion is None:
            rectified = self._rectify(frame, None)
            clock.lap("rectify")
            masks = self.masker.masks(frame.joint_names, frame.joint_angles) if self.masker else None
            clock.lap("arm_mask")
            return self._detect(rectified, masks, clock, timings)
        T_pred = self._T_rect_cam @ camera_motion @ invert_T(self._T_rect_cam) @ self._T_rect_obj
        prior = None
        if self.orientation is not None and self.orientation.active:
            R_pred, rotation_information = self.orientation.prediction(self._R_world_rect(T_world_cam))
            T_pred = make_T(R_pred, T_pred[:3, 3])
            prior = np.zeros((6, 6))
            prior[:3, :3] = rotation_information
        rois, span = self._rois(T_pred), self._depth_span(T_pred)
        rectified = self._rectify(frame, self._regions(rois))
        clock.lap("rectify")
        masks = self.masker.masks(frame.joint_names, frame.joint_angles) if self.masker else None
        clock.lap("arm_mask")
        evidence = self._evidence(rectified, masks, rois, self.evidence)
        clock.lap("evidence")
        disparity = self._disparity(rectified, masks, evidence, rois["left"], span) if self.config.depth else None
        clock.lap("stereo")
        refined = self.optimizer.refine(T_pred, evidence, disparity=disparity, prior=prior)
        clock.lap("refine")
        estimate = self._judge(refined, evidence, rectified, masks, timings, fallback=T_pred)
        clock.lap("judge")
        doubtful = estimate.state == "tracking" and estimate.confidence < self.config.recheck_below
        self._doubtful = self._doubtful + 1 if doubtful else 0
        if self._doubtful >= self.config.recheck_after:
            self._doubtful = 0
            return self._recheck(frame, masks, estimate, clock, timings)
        return self._with_total(estimate)

    def _rectify(self, frame: LiveFrame, regions: dict[str, Roi] | None) -> dict[str, NDArray[np.uint8]]:
        """Both raw images undistorted and rectified, whole or only inside each side's region (zeros elsewhere)."""
        if regions is None:
            return {side: cv2.remap(np.ascontiguousarray(frame.rgb[side]), *self._maps[side], cv2.INTER_LINEAR) for side in SIDES}
        w, h = self.size
        out = {}
        for side in SIDES:
            x0, y0, x1, y1 = regions[side]
            image = np.zeros((h, w, 3), np.uint8)
            map1, map2 = (np.ascontiguousarray(m[y0:y1, x0:x1]) for m in self._maps[side])
            image[y0:y1, x0:x1] = cv2.remap(np.ascontiguousarray(frame.rgb[side]), map1, map2, cv2.INTER_LINEAR)
            out[side] = image
        return out

    def _regions(self, rois: dict[str, Roi]) -> dict[str, Roi] | None:
        """What tracking rectifies of each camera: its ROI and the band around the silhouette the evidence's
        `update` reads (None: the whole images, for evidence that needs a pose to work at all).

        The stereo sees nothing else either: it matches the object's pixels only (`object_only`). For a
        near pipe across the view (the slowest frames) that is 27 % fewer pixels than the rectangle
        covering both ROIs and the stereo strip, which it replaced; for a wide, flat ROI 23 % more.
        """
        if self.evidence.needs_pose:
            return None
        m, (w, h) = self.evidence.context_px, self.size
        return {side: clip_roi((x0 - m, y0 - m, x1 + m, y1 + m), w, h) for side, (x0, y0, x1, y1) in rois.items()}

    def _strip_start(self, x0: int, near: float) -> int:
        """The first column the stereo strip of a ROI starting at x0 needs: the largest disparity (depth `near`) further left."""
        return max(0, x0 - int(self._fB / near) - 16)

    def _depth_span(self, T_rect_obj: NDArray[np.float64]) -> tuple[float, float]:
        """The nearest and farthest depth the body can have around this pose (its own span plus a margin)."""
        z = (self.body.hull_vertices @ T_rect_obj[:3, :3].T + T_rect_obj[:3, 3])[:, 2]
        margin = 0.1 + 0.05 * float(np.max(z))
        return max(float(np.min(z)) - margin, 0.1), float(np.max(z)) + margin

    def _detect(self, rectified, masks, clock: _Clock, timings: dict[str, float]) -> PoseEstimate:
        """Search the whole frame; the best detection is judged like a tracked estimate."""
        best = self._best_detection(rectified, masks)
        clock.lap("detect")
        if best is None:
            return self._estimate(self.state, 0.0, timings, "object not found in both images")
        found, evidence, _ = best
        estimate = self._judge(found.refinement, evidence, rectified, masks, timings, fallback=None)
        clock.lap("judge")
        return self._with_total(estimate)

    def _best_detection(self, rectified, masks) -> tuple[Detection, dict[str, EvidenceImage], float] | None:
        """The detector's levels in turn until one's silhouette IoU passes; the best with its evidence and IoU, or None."""
        best = None
        for found in self.detector.detections(rectified, masks, self._stereo_of_poses(rectified, masks)):
            evidence = self._evidence(rectified, masks, self._rois(found.refinement.T_rect_obj), found.evidence)
            iou = min(silhouette_iou(found.refinement.contours[side].silhouette, evidence[side]) for side in SIDES)
            if best is None or iou > best[2]:
                best = (found, evidence, iou)
            if iou >= self.config.accept_iou:
                break
        return best

    def _stereo_of_poses(self, rectified, masks) -> StereoOfPoses | None:
        """The stereo the detector scores hypotheses with (None without the depth modality)."""
        if not self.config.depth:
            return None
        return lambda poses, evidence: self._disparity_of_poses(rectified, masks, evidence, poses)

    def _recheck(self, frame: LiveFrame, masks, tracked: PoseEstimate, clock: _Clock, timings: dict[str, float]) -> PoseEstimate:
        """Detect afresh in a frame whose tracked pose stayed doubtful; the detection takes over if it clearly scores higher.

        A failure inside the re-check keeps the tracked estimate, which this frame has already committed."""
        try:
            rectified = self._rectify(frame, None)
            best = self._best_detection(rectified, masks)
            better = best is not None and best[2] >= self.config.accept_iou and self._clearly_better(best[0], rectified, masks)
        except (cv2.error, np.linalg.LinAlgError, ValueError):
            log.exception("re-check failed; the tracked estimate stands")
            better = False
        clock.lap("recheck")
        if not better:
            return self._with_total(tracked)
        found, evidence, _ = best
        self.evidence.reset()  # the histograms learned the doubtful pose's silhouette this frame: relearn from the detection's
        estimate = self._judge(found.refinement, evidence, rectified, masks, timings, fallback=None)
        clock.lap("judge")
        return self._with_total(estimate)

    def _clearly_better(self, found: Detection, rectified, masks) -> bool:
        """Whether the detection outscores the tracked pose by the re-check's margin and floor.

        Both poses are scored as the detector scores its hypotheses, in one evidence image and one
        stereo covering both, so neither gains from its own region of interest; and both on the
        network's plain evidence and on the level the detection was found at (its core, in haze),
        so the detection does not win only by being judged on the evidence it was fitted to."""
        if self._T_rect_obj is None:  # only for mypy: a `tracking` estimate holds a pose
            return False
        poses = [self._T_rect_obj, found.refinement.T_rect_obj]
        rois = {side: _covering(self._roi(T, P) for T in poses) for side, P in self.optimizer.projections.items()}
        stereo = self._stereo_of_poses(rectified, masks)
        for provider in dict.fromkeys((self.detector.evidence, found.evidence)):
            shared = self._evidence(rectified, masks, rois, provider)
            disparity = None if stereo is None else stereo(poses, shared)
            kept, detected = (self.detector.score(T, shared, disparity) for T in poses)
            if detected < max(kept + self.config.recheck_margin, self.config.recheck_min_score):
                log.debug("re-check: the track stands (score %.2f against the detection's %.2f)", kept, detected)
                return False
        log.info("re-check: the detection (score %.2f) replaces the doubtful track (%.2f)", detected, kept)
        return True

    def _judge(self, refined: Refinement, evidence, rectified, masks, timings, fallback) -> PoseEstimate:
        """Accept or reject the refined pose by its silhouette IoU in both cameras; set state and confidence."""
        iou = min(silhouette_iou(refined.contours[side].silhouette, evidence[side]) for side in SIDES)
        steady = 0.0 if fallback is None else stability(fallback, refined.T_rect_obj)
        if iou >= self.config.accept_iou:
            self._T_rect_obj = refined.T_rect_obj
            self._rejections = 0
            self._settled = min(self.config.settle_frames, self._settled + 1) if fallback is not None else 0
            self.state = "tracking"
            R_cam_obj = self._T_rect_cam[:3, :3].T @ refined.T_rect_obj[:3, :3]
            self._covariance = covariance_cam(refined.equations.H, R_cam_obj, self.config.covariance_inflation, self.body.symmetry_axes)
            for side in SIDES:
                self.evidence.update(side, rectified[side], refined.contours[side].silhouette, None if masks is None else masks[side])
            self._remember_orientation(refined, detected=fallback is None)
            confidence = confidence_from_iou(iou) * steady * self._settled / self.config.settle_frames
            return self._estimate("tracking", confidence, timings)
        self._rejections += 1
        if fallback is not None:
            self._T_rect_obj = fallback  # carried by the camera's motion until the evidence agrees again
        if self._rejections >= self.config.lost_after or self._T_rect_obj is None:
            self.state = "lost"
        return self._estimate(self.state, 0.0, timings, f"silhouette IoU {iou:.2f} too low")

    def _R_world_rect(self, T_world_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """The rectified left frame's orientation in navigation's world frame."""
        return T_world_cam[:3, :3] @ self._T_rect_cam[:3, :3].T

    def _remember_orientation(self, refined: Refinement, detected: bool) -> None:
        """Show the orientation memory an accepted estimate (a detection starts it afresh)."""
        if self.orientation is None or self._T_world_cam is None:  # the latter only for mypy: _process set it
            return
        if detected:
            self.orientation.reset()
        R_world_obj = self._R_world_rect(self._T_world_cam) @ refined.T_rect_obj[:3, :3]
        self.orientation.observe(R_world_obj, refined.equations.H, refined.data_pull)

    def _evidence(self, rectified, masks, rois: dict[str, Roi], provider: Evidence) -> dict[str, EvidenceImage]:
        """Object probability of each camera's ROI, arm pixels masked."""
        out = {}
        for side, roi in rois.items():
            image = rectified[side]
            if self.preprocessor is not None:
                image = image.copy()
                x0, y0, x1, y1 = roi
                image[y0:y1, x0:x1] = self.preprocessor(np.ascontiguousarray(image[y0:y1, x0:x1]))
            prob = provider.probability(side, image, roi)
            out[side] = EvidenceImage.of(prob, roi, None if masks is None else masks[side], provider.edge_bias_px)
        return out

    def _disparity(self, rectified, masks, evidence: dict[str, EvidenceImage], roi: Roi, span: tuple[float, float]) -> DisparityImage:
        """Stereo disparity of the left ROI's object pixels, searched only over the disparities the body's depth span allows."""
        fB = self._fB
        near, far = span
        x_lo = self._strip_start(roi[0], near)
        box = (x_lo, roi[1], roi[2], roi[3])
        grey = {side: object_only(cv2.cvtColor(rectified[side][roi[1] : roi[3], x_lo : roi[2]], cv2.COLOR_RGB2GRAY), evidence[side], box) for side in SIDES}
        local = self.stereo.compute(grey["left"], grey["right"], (roi[0] - x_lo, 0, roi[2] - x_lo, roi[3] - roi[1]), (fB / far, fB / near))
        disparity = local.disparity
        if masks is not None:
            disparity = np.where(masks["left"][roi[1] : roi[3], roi[0] : roi[2]], np.nan, disparity)
        return DisparityImage(disparity, roi[0], roi[1])

    def _disparity_of_poses(self, rectified, masks, evidence: dict[str, EvidenceImage], poses: list[NDArray[np.float64]]) -> DisparityImage:
        """One disparity image covering every pose's left ROI and depth span (detection's hypotheses)."""
        rois = [self._roi(T, self.optimizer.projections["left"]) for T in poses]
        spans = [self._depth_span(T) for T in poses]
        roi = _covering(rois)
        return self._disparity(rectified, masks, evidence, roi, (min(s[0] for s in spans), max(s[1] for s in spans)))

    def _rois(self, T_rect_obj: NDArray[np.float64]) -> dict[str, Roi]:
        """Each camera's ROI around the pose."""
        return {side: self._roi(T_rect_obj, P) for side, P in self.optimizer.projections.items()}

    def _roi(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64]) -> Roi:
        """The projected bounding box of the model's vertices, grown, clipped to the image."""
        X = self.body.hull_vertices @ T_rect_obj[:3, :3].T + T_rect_obj[:3, 3]
        if np.any(X[:, 2] <= 0.05):  # the body reaches the camera plane: its box is that of the vertices in front
            X = self.body.vertices @ T_rect_obj[:3, :3].T + T_rect_obj[:3, 3]
            X = X[X[:, 2] > 0.05]
        w, h = self.size
        if len(X) == 0:
            return 0, 0, w, h
        uv = projection(P, X)
        lo, hi = uv.min(axis=0), uv.max(axis=0)
        grow = self.config.roi_growth * (hi - lo) / 2 + self.config.roi_pad_px
        x0, y0 = np.floor(np.maximum(lo - grow, 0)).astype(int)
        x1, y1 = np.ceil(np.minimum(hi + grow, [w, h])).astype(int)
        if x1 - x0 < 8 or y1 - y0 < 8:
            return 0, 0, w, h
        return int(x0), int(y0), int(x1), int(y1)

    def _with_total(self, estimate: PoseEstimate) -> PoseEstimate:
        """The estimate with its timings' total redone after the last lap (the quality check and learning)."""
        estimate.timings_ms["total"] = sum(v for k, v in estimate.timings_ms.items() if k != "total")
        return estimate

    def _estimate(self, state: str, confidence: float, timings: dict[str, float], reason: str = "") -> PoseEstimate:
        T = None if self._T_rect_obj is None else invert_T(self._T_rect_cam) @ self._T_rect_obj
        timings["total"] = sum(timings.values())
        return PoseEstimate(T, self._covariance.copy(), state, confidence, timings, reason)

    def input_problem(self, frame: LiveFrame) -> str | None:
        """What makes this frame unusable, or None."""
        w, h = self.size
        for side in SIDES:
            image = frame.rgb.get(side) if isinstance(frame.rgb, dict) else None
            if image is None:
                return f"the {side} image is missing"
            if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.shape != (h, w, 3):
                shape = getattr(image, "shape", None)
                return f"the {side} image must be {h}x{w}x3 uint8, got {getattr(image, 'dtype', type(image).__name__)} {shape}"
        problem = self.robot.joint_state_problem(tuple(frame.joint_names), np.asarray(frame.joint_angles, dtype=float))
        if problem is not None:
            return problem
        T = np.asarray(frame.T_world_vehicle_nav, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or abs(np.linalg.det(T[:3, :3]) - 1.0) > 1e-3:
            return "the navigation pose is not a finite rigid transform"
        if self._last_stamp_ns is not None and int(frame.stamp_ns) <= self._last_stamp_ns:
            return f"timestamp {int(frame.stamp_ns)} ns does not follow the previous {self._last_stamp_ns} ns"
        return None


def _covering(boxes: Iterable[Roi]) -> Roi:
    """The smallest rectangle covering every box."""
    boxes = list(boxes)
    return min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes)


def object_only(grey: NDArray[np.uint8], evidence: EvidenceImage, box: Roi) -> NDArray[np.uint8]:
    """The grey crop `box` (full-image coordinates) with every pixel the evidence does not call object set to black.

    A textureless body has little of its own to match: semi-global matching gives its pixels the
    disparity of the seabed's texture that shares their blocks. At the true pose on the test split
    the object's pixels read a median 1.9 px (4 %) too far in clear water and 2.5-2.8 px in haze;
    with the background black, 1.3 px in clear water. Black around the object leaves its outline as
    the texture to match. Turbid grasp-ready within 1.2 m went 83.5 -> 84.2 % on the test split and
    87.3 -> 96.8 % on a second set (test.yaml with seed 21).
    """
    x0, y0, x1, y1 = box
    keep = np.zeros(grey.shape, bool)
    h, w = evidence.probability.shape
    ex0, ey0 = max(x0, evidence.x0), max(y0, evidence.y0)
    ex1, ey1 = min(x1, evidence.x0 + w), min(y1, evidence.y0 + h)
    if ex1 > ex0 and ey1 > ey0:
        object_pixels = evidence.probability[ey0 - evidence.y0 : ey1 - evidence.y0, ex0 - evidence.x0 : ex1 - evidence.x0] > UNINFORMATIVE
        keep[ey0 - y0 : ey1 - y0, ex0 - x0 : ex1 - x0] = object_pixels
    return np.where(keep, grey, 0).astype(np.uint8)


class _Clock:
    """Wall-clock laps into a timings dict (ms)."""

    def __init__(self, timings: dict[str, float]):
        self.timings, self._t = timings, time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = self.timings.get(name, 0.0) + 1e3 * (now - self._t)
        self._t = now
