"""The model-based stereo pose tracker: rectify, mask the arm, gather evidence, refine, judge.

`Tracker.process(frame)` runs one stereo frame through the components (each configurable and
testable alone), and only coordinates them: rectification maps from the rig (`rectify.py`), the
arm and hand mask from kinematics (`arm_mask.py`), the regions of interest around the prediction
(`roi.py`), the object evidence (segmentation network, or colour histograms for the ablation;
`evidence.py`) and the ROI stereo (`roi_stereo.py`) read through the frame's view (`view.py`),
the detector when there is no pose (`detector.py`), the optimizer over the region and depth
modalities of both cameras (`optimizer.py`, `modalities/`), and the quality check that sets the
state (`searching` until a first lock, `tracking`, `lost` after repeated rejections) and a
confidence (`quality.py`). While tracking, the prediction's orientation comes from a world-frame
memory of the resting object's (`orientation_memory.py`), which holds it where the evidence barely
constrains it. A track that stays untrusted for several frames, or has been followed for a while,
is re-checked by the detector, one of whose hypotheses takes over only when it fits clearly better
(`recheck.py`); the hypotheses a lock beat, and its twins, are followed in the world frame and
compared with the track every few frames, and one that keeps winning takes over (`rivals.py`); the
confidence says how clearly the pose beat its rivals when last compared (`hypotheses.py`). Once the gripper has closed
on the object (the finger encoders say so), the object moves with the hand: the prediction comes
from the hand's kinematics and the grasp offset seen at closing, the state is `held`, and the
confidence says how much of the object shows between the fingers (`in_hand.py`).
Bad input never raises out of `process`: it yields a `lost` estimate with a reason and leaves the
tracker's state as it was.

Frames: internally the pose is T_rect_obj, in the rectified left frame (`R1 @` the left optical
frame); the estimate is reported as T_cam_left_obj in the optical frame.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, fields, replace

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import invert_T, make_T
from maris_vision.objects.model import ObjectModel
from maris_vision.perception.arm_mask import ArmMasker
from maris_vision.perception.body import Body
from maris_vision.perception.detector import Detection, Detector
from maris_vision.perception.evidence import Evidence, EvidenceImage, FusedEvidence, HistogramEvidence, SegnetEvidence
from maris_vision.perception.frame import LiveFrame
from maris_vision.perception.in_hand import InHand, InHandParams
from maris_vision.perception.modalities.base import Measurements, Modality
from maris_vision.perception.modalities.depth import DepthModality
from maris_vision.perception.modalities.region import region_modalities
from maris_vision.perception.optimizer import Optimizer, OptimizerParams, Refinement
from maris_vision.perception.orientation_memory import OrientationMemory, OrientationMemoryParams
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.quality import covariance_cam, position_sigma, stability, track_quality, weaker_iou
from maris_vision.perception.recheck import Recheck, RecheckParams
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.rivals import RivalParams, Rivals
from maris_vision.perception.roi import RoiGeometry
from maris_vision.perception.roi_stereo import ObjectStereo
from maris_vision.perception.view import FrameView
from maris_vision.rig import SIDES, StereoRig
from maris_vision.robot import UVMSModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrackerConfig:
    """Switches for the ablation and the tracker's thresholds."""

    arm_mask: bool = True
    segnet: bool = True  # False: colour histograms track (the network still initialises)
    fuse_histograms: bool = True  # the network's vote and colour histograms' combined
    preprocess: bool = False  # backscatter removal, white balance, CLAHE on the ROI: off, it measured worse (docs/benchmarks.md)
    depth: bool = True  # stereo depth on the ROI joins the region modality
    remember_orientation: bool = True  # predict the resting object's orientation from its world-frame memory
    follow_rivals: bool = True  # compare the hypotheses a lock beat with the track now and then (`rivals.py`)
    in_hand: bool = True  # once the gripper closes on the object, follow it with the hand (`in_hand.py`)
    roi_growth: float = 0.25  # ROI = predicted silhouette box grown by this share of its size...
    roi_pad_px: int = 12  # ...plus this many pixels
    accept_iou: float = 0.6  # below this in either camera the frame's estimate is rejected
    lost_after: int = 3  # consecutive rejected frames before the state is `lost`
    covariance_inflation: float = 4.0
    settle_frames: int = 3  # confidence ramps up over this many tracked frames after a detection
    optimizer: OptimizerParams = field(default_factory=OptimizerParams)
    orientation_memory: OrientationMemoryParams = field(default_factory=OrientationMemoryParams)
    recheck: RecheckParams = field(default_factory=RecheckParams)
    rivals: RivalParams = field(default_factory=RivalParams)
    grip: InHandParams = field(default_factory=InHandParams)

    @classmethod
    def with_switches(cls, **switches: bool) -> TrackerConfig:
        """The default configuration with some switches set (`arm_mask=False`, `preprocess=True`, ...); MarisError on an unknown one."""
        unknown = set(switches) - set(SWITCHES)
        if unknown:
            raise MarisError(f"unknown tracker switch {sorted(unknown)}; known: {list(SWITCHES)}")
        return replace(cls(), **switches)


# The ablation switches (`maris eval --no-arm-mask`, `--preprocess`, the service config's `tracker:`, the bench's variants):
# the configuration's boolean fields.
SWITCHES = tuple(f.name for f in fields(TrackerConfig) if f.type == "bool")


class Tracker:
    """Tracks one object, given as a model (mesh), in a calibrated stereo rig on the UVMS."""

    def __init__(self, rig: StereoRig, model: ObjectModel, robot: UVMSModel | None = None,
                 config: TrackerConfig = TrackerConfig(), weights: str | None = None):  # fmt: skip
        """Prepare every component once: body, rectification maps, arm masker, evidence, modalities, optimizer, detector."""
        self.rig, self.config = rig, config
        self.robot = robot or UVMSModel()
        self.body = Body(model)
        self.size = rig.size
        projections = {"left": rig.P1, "right": rig.P2}
        self.rectifier = Rectifier(rig)
        self._T_rect_cam = rig.T_rect_cam_left
        self.geometry = RoiGeometry(self.body, projections, self.size, config.roi_growth, config.roi_pad_px)
        self.masker = ArmMasker(rig, self.robot) if config.arm_mask else None
        segnet = SegnetEvidence(weights)
        self.evidence: Evidence = (FusedEvidence(segnet) if config.fuse_histograms else segnet) if config.segnet else HistogramEvidence()
        self.preprocessor = Preprocessor() if config.preprocess else None
        modalities: list[Modality] = list(region_modalities(projections, self.size))
        depth = None
        if config.depth:
            depth = DepthModality(self.body, rig.P1, rig.baseline_m)
            modalities.append(depth)
        self.stereo = ObjectStereo(float(rig.P1[0, 0]) * rig.baseline_m) if config.depth else None  # disparity = f B / depth
        self.optimizer = Optimizer(self.body, projections, self.size, modalities, config.optimizer)
        self.detector = Detector(self.body, self.optimizer, segnet, depth)
        self.recheck = Recheck(self.detector, config.recheck)
        self.rivals = Rivals(self.detector, config.rivals) if config.follow_rivals else None
        self.orientation = (OrientationMemory(self.body.symmetry_axes, config.optimizer.translation_damping, config.orientation_memory)
                            if config.remember_orientation else None)  # fmt: skip
        self.grip = InHand(rig, self.robot, self.body, config.grip) if config.in_hand else None
        self.reset()

    def reset(self) -> None:
        """Forget the object's pose: the next frame starts a search."""
        self.state = "searching"
        self._T_rect_obj: NDArray[np.float64] | None = None
        self._T_world_cam: NDArray[np.float64] | None = None  # navigation's camera pose at the latest frame
        self._last_stamp_ns: int | None = None
        self._rejections = 0
        self._settled = 0  # consecutive tracked frames since the last detection, up to settle_frames
        self._decisiveness = 1.0  # how clearly the track's pose beat its rivals when last compared (`hypotheses.py`)
        self._covariance = np.diag([1.0] * 3 + [np.pi**2 / 3] * 3)
        self.evidence.reset()
        self.recheck.reset()
        if self.rivals is not None:
            self.rivals.reset()
        if self.orientation is not None:
            self.orientation.reset()
        if self.grip is not None:
            self.grip.reset()

    def process(self, frame: LiveFrame) -> PoseEstimate:
        """One stereo frame in, one pose estimate out (never raises for bad data; an unusable frame is `refused`)."""
        try:
            return self._process(frame)
        except (cv2.error, np.linalg.LinAlgError, ValueError) as exc:  # degenerate data deep inside a component
            log.exception("frame failed")
            self._rejections += 1
            return self._estimate("lost", 0.0, {}, f"frame failed: {type(exc).__name__}: {str(exc).splitlines()[0]}")

    def _process(self, frame: LiveFrame) -> PoseEstimate:
        timings: dict[str, float] = {}
        clock = _Clock(timings)
        problem = self._input_problem(frame)
        if problem is not None:
            log.warning("frame rejected: %s", problem)
            return self._estimate("lost", 0.0, timings, problem, refused=True)
        self._last_stamp_ns = int(frame.stamp_ns)
        T_world_cam = np.asarray(frame.T_world_vehicle_nav, float) @ self.rig.T_vehicle_cam_left
        camera_motion = None if self._T_world_cam is None else invert_T(T_world_cam) @ self._T_world_cam
        self._T_world_cam = T_world_cam
        if self.grip is not None:
            T_held = self.grip.predict(tuple(frame.joint_names), frame.joint_angles, self._T_rect_obj if self.state == "tracking" else None)
            if T_held is not None:
                return self._held(frame, T_held, clock, timings)
            if self.state == "held":  # the hand let go: track on from the last held pose, the confidence ramping up afresh
                self.state = "tracking"
        searching = self._T_rect_obj is None or self.state == "lost" or (self.evidence.needs_pose and self.state != "tracking")
        if searching or camera_motion is None:
            view = self._view(frame, None, clock)
            return self._detect(view, clock, timings)
        T_pred = self._T_rect_cam @ camera_motion @ invert_T(self._T_rect_cam) @ self._T_rect_obj
        prior = None
        if self.orientation is not None and self.orientation.active:
            R_pred, rotation_information = self.orientation.prediction(self._T_world_rect(T_world_cam)[:3, :3])
            T_pred = make_T(R_pred, T_pred[:3, 3])
            prior = np.zeros((6, 6))
            prior[:3, :3] = rotation_information
        contest = self.rivals is not None and self.state == "tracking" and self.rivals.due()
        rivals = self.rivals.poses(self._T_world_rect(T_world_cam)) if contest else []
        view, evidence, refined = self._refine(frame, T_pred, prior, clock, also=rivals)
        estimate = self._judge(refined, evidence, view, timings, fallback=T_pred)
        clock.lap("judge")
        if self.recheck.due(estimate):
            replaced = self._recheck(frame, view.masks, clock, timings)
            if replaced is not None:
                return replaced
        if contest and self.state == "tracking":
            return self._contest(view, estimate, T_world_cam, clock, timings)
        return self._with_total(estimate)

    def _refine(self, frame: LiveFrame, T_pred: NDArray[np.float64], prior: NDArray[np.float64] | None,
                clock: _Clock, also: list[NDArray[np.float64]] | None = None) -> tuple[FrameView, dict[str, EvidenceImage], Refinement]:  # fmt: skip
        """The frame's view and evidence around a predicted pose, and the pose refined from it; the view also covers
        the poses `also` (rivals to compare)."""
        # Evidence that needs a pose to work at all reads the whole images; otherwise the ROIs and the band
        # around the silhouette its learning reads. The stereo sees nothing else either (object pixels only).
        seen = self.geometry.covering([T_pred, *(also or [])])
        regions = None if self.evidence.needs_pose else self.geometry.regions(seen, self.evidence.context_px)
        view = self._view(frame, regions, clock)
        return view, *self._refine_in(view, T_pred, prior, clock)

    def _refine_in(self, view: FrameView, T_pred: NDArray[np.float64], prior: NDArray[np.float64] | None,
                   clock: _Clock, provider: Evidence | None = None) -> tuple[dict[str, EvidenceImage], Refinement]:  # fmt: skip
        """The evidence around a predicted pose in a view that covers it (the tracker's, or `provider`'s), and the pose
        refined from it."""
        rois, span = self.geometry.rois(T_pred), self.geometry.depth_span(T_pred)
        evidence = view.evidence(rois, provider or self.evidence)
        clock.lap("evidence")
        disparity = view.disparity(evidence, rois["left"], span)
        clock.lap("stereo")
        refined = self.optimizer.refine(T_pred, Measurements(evidence, disparity), prior=prior)
        clock.lap("refine")
        return evidence, refined

    def _held(self, frame: LiveFrame, T_pred: NDArray[np.float64], clock: _Clock, timings: dict[str, float]) -> PoseEstimate:
        """The object in the closed hand: the hand's prediction refined on what shows between the fingers, judged by `in_hand.py`.

        The world-frame memories of a resting object (orientation, the confidence's ramp) start afresh: it has moved."""
        assert self.grip is not None  # only _process calls this, with a grip
        _, evidence, refined = self._refine(frame, T_pred, self.grip.prior, clock)
        held = self.grip.judge(T_pred, refined, evidence)
        if self.rivals is not None:  # poses of the object where it rested: it has moved
            self.rivals.reset()
        self._T_rect_obj, self.state, self._rejections, self._settled = held.T_rect_obj, "held", 0, 0
        R_cam_obj = self._T_rect_cam[:3, :3].T @ held.T_rect_obj[:3, :3]
        self._covariance = covariance_cam(refined.equations.H + self.grip.prior, R_cam_obj, self.config.covariance_inflation, self.body.symmetry_axes)
        if self.orientation is not None:
            self.orientation.reset()
        clock.lap("judge")
        return self._with_total(self._estimate("held", held.confidence, timings, held.reason))

    def _view(self, frame: LiveFrame, regions, clock: _Clock) -> FrameView:
        """The frame rectified (whole, or inside `regions`) and its arm masks, timed."""
        rectified = self.rectifier.pair(frame.rgb, regions)
        clock.lap("rectify")
        masks = self.masker.masks(frame.joint_names, frame.joint_angles) if self.masker else None
        clock.lap("arm_mask")
        return FrameView(rectified, masks, self.geometry, self.stereo, self.preprocessor)

    def _detect(self, view: FrameView, clock: _Clock, timings: dict[str, float]) -> PoseEstimate:
        """Search the whole frame; the best detection is judged like a tracked estimate."""
        best = self._best_detection(view)
        clock.lap("detect")
        if best is None:
            return self._estimate(self.state, 0.0, timings, "object not found in both images")
        found, evidence, _ = best
        self._decisiveness = found.decisiveness
        self.recheck.reset()  # a new lock: no run of doubt, no back-off
        self._follow(found.refinement.T_rect_obj, [rival.refinement.T_rect_obj for rival in found.rivals])
        estimate = self._judge(found.refinement, evidence, view, timings, fallback=None)
        clock.lap("judge")
        return self._with_total(estimate)

    def _follow(self, T_locked: NDArray[np.float64], rivals: list[NDArray[np.float64]]) -> None:
        """Follow the poses a new lock beat, and its twins (rectified left frame, this frame's camera)."""
        if self.rivals is not None and self._T_world_cam is not None:  # the latter only for mypy: _process set it
            self.rivals.start(self._T_world_rect(self._T_world_cam), T_locked, rivals)

    def _best_detection(self, view: FrameView) -> tuple[Detection, dict[str, EvidenceImage], float] | None:
        """The detector's levels in turn until one's silhouette IoU passes; the best with its evidence and IoU, or None."""
        best = None
        for found in self.detector.detections(view):
            evidence = view.evidence(self.geometry.rois(found.refinement.T_rect_obj), found.evidence)
            iou = weaker_iou(found.refinement.silhouettes, evidence)
            if best is None or iou > best[2]:
                best = (found, evidence, iou)
            if iou >= self.config.accept_iou:
                break
        return best

    def _recheck(self, frame: LiveFrame, masks, clock: _Clock, timings: dict[str, float]) -> PoseEstimate | None:
        """Detect afresh in a frame whose track is due a re-check; one of the detection's hypotheses takes over if it
        clearly scores higher (its estimate is returned), and the verdict's decisiveness scales the confidence from now on.

        None when the track stands (the tracked estimate this frame has already committed), a failure inside the
        re-check included."""
        replacement = None
        try:
            view = FrameView(self.rectifier.pair(frame.rgb), masks, self.geometry, self.stereo, self.preprocessor)
            best = self._best_detection(view)
            if best is not None and best[2] >= self.config.accept_iou and self._T_rect_obj is not None:
                found = best[0]
                verdict = self.recheck.verdict(view, self._T_rect_obj, found)
                self._decisiveness = verdict.decisiveness
                if verdict.replacement is not None:
                    hypotheses = (found.refinement, *(rival.refinement for rival in found.rivals))
                    replacement = hypotheses[verdict.replacement]
                    self._follow(replacement.T_rect_obj, [self._T_rect_obj] + [h.T_rect_obj for h in hypotheses if h is not replacement])
            else:
                self.recheck.stood()  # nothing to compare with: the track stands as after a verdict
        except (cv2.error, np.linalg.LinAlgError, ValueError):
            log.exception("re-check failed; the tracked estimate stands")
            self.recheck.stood()
        clock.lap("recheck")
        if replacement is None:
            return None
        self.recheck.reset()
        evidence = best[1] if replacement is found.refinement else view.evidence(self.geometry.rois(replacement.T_rect_obj), found.evidence)
        self.evidence.reset()  # the histograms learned the doubtful pose's silhouette this frame: relearn from the detection's
        estimate = self._judge(replacement, evidence, view, timings, fallback=None)
        clock.lap("judge")
        return self._with_total(estimate)

    def _contest(self, view: FrameView, tracked: PoseEstimate, T_world_cam: NDArray[np.float64], clock: _Clock,
                 timings: dict[str, float]) -> PoseEstimate:  # fmt: skip
        """Compare the rivals with the tracked pose (`rivals.py`): one that has won enough comparisons is refined in
        full and judged as a new lock; the comparison's decisiveness scales the confidence from now on.

        A failure inside the comparison keeps the tracked estimate, which this frame has already committed."""
        assert self.rivals is not None and self._T_rect_obj is not None  # only _process calls this, while tracking
        try:
            outcome = self.rivals.compare(view, self._T_rect_obj, self._T_world_rect(T_world_cam))
            clock.lap("rivals")
            if outcome.decisiveness is not None:
                self._decisiveness = outcome.decisiveness
            if outcome.replacement is None:
                return self._with_total(tracked)
            # Judged on the network's evidence: this frame's histograms learned the silhouette of the pose it beat.
            evidence, refined = self._refine_in(view, outcome.replacement.T_rect_obj, None, clock, self.detector.evidence)
        except (cv2.error, np.linalg.LinAlgError, ValueError):
            log.exception("comparison of rivals failed; the tracked estimate stands")
            clock.lap("rivals")
            return self._with_total(tracked)
        if weaker_iou(refined.silhouettes, evidence) < self.config.accept_iou:
            log.info("the rival that won its comparisons does not fit well enough to take over; the track stands")
            self._decisiveness = 0.0  # it stands beaten
            return self._with_total(tracked)
        self._follow(refined.T_rect_obj, [self._T_rect_obj, *self.rivals.poses(self._T_world_rect(T_world_cam))])
        self.recheck.reset()
        self.evidence.reset()  # the histograms learned the beaten pose's silhouette this frame: relearn from the rival's
        estimate = self._judge(refined, evidence, view, timings, fallback=None)
        clock.lap("judge")
        return self._with_total(estimate)

    def _judge(self, refined: Refinement, evidence: dict[str, EvidenceImage], view: FrameView, timings, fallback) -> PoseEstimate:
        """Accept or reject the refined pose by its silhouette IoU in both cameras; set state and confidence."""
        iou = weaker_iou(refined.silhouettes, evidence)
        steady = 0.0 if fallback is None else stability(fallback, refined.T_rect_obj)
        if iou >= self.config.accept_iou:
            self._T_rect_obj = refined.T_rect_obj
            self._rejections = 0
            self._settled = min(self.config.settle_frames, self._settled + 1) if fallback is not None else 0
            self.state = "tracking"
            R_cam_obj = self._T_rect_cam[:3, :3].T @ refined.T_rect_obj[:3, :3]
            self._covariance = covariance_cam(refined.equations.H, R_cam_obj, self.config.covariance_inflation, self.body.symmetry_axes)
            for side in SIDES:
                self.evidence.update(side, view.rectified[side], refined.contours[side].silhouette, None if view.masks is None else view.masks[side])
            self._remember_orientation(refined, detected=fallback is None)
            # A pose that barely beat a distinct rival is unsure however well it fits (`hypotheses.py`).
            cues = {"iou": iou, "stability": steady, "settled": self._settled / self.config.settle_frames,
                    "decisiveness": self._decisiveness, "in_view": self.geometry.in_view(refined.T_rect_obj),
                    "position_sigma_m": position_sigma(self._covariance), "depth_m": float(refined.T_rect_obj[2, 3])}  # fmt: skip
            return self._estimate("tracking", track_quality(cues), timings, cues=cues)
        self._rejections += 1
        if fallback is not None:
            self._T_rect_obj = fallback  # carried by the camera's motion until the evidence agrees again
        if self._rejections >= self.config.lost_after or self._T_rect_obj is None:
            self.state = "lost"
        return self._estimate(self.state, 0.0, timings, f"silhouette IoU {iou:.2f} too low")

    def _T_world_rect(self, T_world_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """The rectified left frame's pose in navigation's world frame."""
        return T_world_cam @ invert_T(self._T_rect_cam)

    def _remember_orientation(self, refined: Refinement, detected: bool) -> None:
        """Show the orientation memory an accepted estimate (a detection starts it afresh)."""
        if self.orientation is None or self._T_world_cam is None:  # the latter only for mypy: _process set it
            return
        if detected:
            self.orientation.reset()
        R_world_obj = self._T_world_rect(self._T_world_cam)[:3, :3] @ refined.T_rect_obj[:3, :3]
        self.orientation.observe(R_world_obj, refined.equations.H, refined.data_pull)

    def _with_total(self, estimate: PoseEstimate) -> PoseEstimate:
        """The estimate with its timings' total redone after the last lap (the quality check and learning)."""
        estimate.timings_ms["total"] = sum(v for k, v in estimate.timings_ms.items() if k != "total")
        return estimate

    def _estimate(self, state: str, confidence: float, timings: dict[str, float], reason: str = "", refused: bool = False,
                  cues: dict[str, float] | None = None) -> PoseEstimate:  # fmt: skip
        T = None if self._T_rect_obj is None else invert_T(self._T_rect_cam) @ self._T_rect_obj
        if self.grip is not None and self.grip.doubted:  # the object may be in the hand, which this resting estimate ignores
            confidence, reason = 0.0, reason or "the gripper has closed away from the tracked pose: the object may be in the hand"
            cues = None  # not what this confidence comes from (and a doubtful frame for the re-check, as before)
        timings["total"] = sum(timings.values())
        return PoseEstimate(T, state, confidence, self._covariance.copy(), timings, reason, refused, cues or {})

    def _input_problem(self, frame: LiveFrame) -> str | None:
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


class _Clock:
    """Wall-clock laps into a timings dict (ms)."""

    def __init__(self, timings: dict[str, float]):
        self.timings, self._t = timings, time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = self.timings.get(name, 0.0) + 1e3 * (now - self._t)
        self._t = now
