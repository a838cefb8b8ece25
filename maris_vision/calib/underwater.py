"""`maris calib`: calibrate the stereo rig from ChArUco views rendered underwater.

The board is moved through the cameras' view in the chosen water (coastal by default) and rendered
with the full raw-image pipeline (water optics, lens distortion, sensor noise). The calibration
sees only those raw images; its result is compared with the model's true cameras.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np
from tqdm import tqdm

from maris_vision.calib.board_model import add_board
from maris_vision.calib.charuco import BoardSpec, CornerDetection, StereoCalibration, calibrate_stereo, detect
from maris_vision.geometry import make_T, quat_wxyz_from_matrix, rotation_about_axis, rotation_angle
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import World, build_world, make_data
from maris_vision.rig import StereoRig, rig_from_model

log = logging.getLogger(__name__)

# The vehicle hovers mid-water so the board never meets the pool floor.
CALIB_ALTITUDE_M = 2.5


@dataclass
class CalibrationReport:
    """Calibration result against the model's truth (pixels, percent, millimetres)."""

    views_rendered: int
    pairs_used: int
    rms_left_px: float
    rms_right_px: float
    rms_stereo_px: float
    focal_error_pct: dict[str, float]
    principal_point_error_px: dict[str, float]
    baseline_m: float
    baseline_true_m: float
    baseline_error_mm: float
    rotation_error_deg: float
    distortion: dict[str, list[float]]
    distortion_true: dict[str, list[float]]

    def summary(self) -> str:
        """A few lines for the terminal."""
        f = self.focal_error_pct
        return "\n".join(
            [
                f"views rendered {self.views_rendered}, stereo pairs used {self.pairs_used}",
                f"reprojection RMS: left {self.rms_left_px:.3f} px, right {self.rms_right_px:.3f} px, stereo {self.rms_stereo_px:.3f} px",
                "focal length error vs model: " + ", ".join(f"{k} {v:+.3f} %" for k, v in f.items()),
                f"baseline {self.baseline_m * 1000:.2f} mm (true {self.baseline_true_m * 1000:.2f} mm, error {self.baseline_error_mm:+.3f} mm)",
                f"extrinsic rotation error {self.rotation_error_deg:.3f} deg",
            ]
        )


def sample_board_poses(rig: StereoRig, board: BoardSpec, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Board poses in the left optical frame spread over the view, range and tilt (both cameras see them)."""
    width_m, height_m = board.size_m
    poses = []
    K = rig.K1
    for _ in range(n):
        z = rng.uniform(0.75, 1.5)
        u = rng.uniform(0.3, 0.7) * rig.image_width - 0.5 * K[0, 0] * rig.baseline_m / z
        v = rng.uniform(0.3, 0.7) * rig.image_height
        centre = z * np.linalg.inv(K) @ np.array([u, v, 1.0])
        R = (
            rotation_about_axis([1, 0, 0], rng.uniform(-0.6, 0.6))
            @ rotation_about_axis([0, 1, 0], rng.uniform(-0.6, 0.6))
            @ rotation_about_axis([0, 0, 1], rng.uniform(-0.3, 0.3))
        )
        origin = centre - R @ np.array([width_m / 2, height_m / 2, 0.0])
        poses.append(make_T(R, origin))
    return poses


def board_world(board: BoardSpec, world_name: str = "pool", seed: int = 0) -> tuple[World, mujoco.MjData, int]:
    """A world with the vehicle hovering mid-water and the board as a mocap body: (world, data, mocap index)."""
    vehicle_pose = make_T(np.eye(3), [0.0, 0.0, CALIB_ALTITUDE_M])
    world = build_world(world_name, objects=(), seed=seed, vehicle_pose=vehicle_pose)
    board_body = add_board(world.spec, board)
    world = dataclasses.replace(world, model=world.spec.compile())
    mocap = int(world.model.body_mocapid[mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, board_body)])
    return world, make_data(world), mocap


def place_board(world: World, data: mujoco.MjData, mocap: int, T_world_board: np.ndarray) -> None:
    """Move the board to a world pose and update kinematics."""
    data.mocap_pos[mocap] = T_world_board[:3, 3]
    data.mocap_quat[mocap] = quat_wxyz_from_matrix(T_world_board[:3, :3])
    mujoco.mj_forward(world.model, data)


def capture(
    water: str, views: int, seed: int, world_name: str, board: BoardSpec
) -> tuple[list[tuple[CornerDetection | None, CornerDetection | None]], StereoRig, list[np.ndarray]]:
    """Render the board at `views` poses underwater; returns the detections per view, the true rig, sample images."""
    rng = np.random.default_rng(seed)
    world, data, mocap = board_world(board, world_name, seed)
    truth = rig_from_model(world.robot_xml)
    params = load_water_class(water).sample(rng)
    detections, samples = [], []
    with StereoRenderer(world, params, seed=seed) as renderer:
        T_world_cam = renderer.camera_pose(data, "left")  # the vehicle hovers still: one pose for all views
        for i, T_cam_board in enumerate(tqdm(sample_board_poses(truth, board, views, rng), desc="calib views", unit="view")):
            place_board(world, data, mocap, T_world_cam @ T_cam_board)
            frame = renderer.render(data, frame_index=i)
            detections.append((detect(board, frame.left.rgb), detect(board, frame.right.rgb)))
            if len(samples) < 4:
                samples.append(np.hstack([frame.left.rgb, frame.right.rgb]))
    return detections, truth, samples


def compare(calib: StereoCalibration, truth: StereoRig, views: int) -> CalibrationReport:
    """The calibration's errors against the true rig."""
    T = np.asarray(calib.T)
    R_err = calib.R @ truth.R.T
    cams = {"left": (calib.left.K, truth.K1), "right": (calib.right.K, truth.K2)}
    return CalibrationReport(
        views_rendered=views,
        pairs_used=calib.n_pairs,
        rms_left_px=calib.left.rms_px,
        rms_right_px=calib.right.rms_px,
        rms_stereo_px=calib.rms_px,
        focal_error_pct={
            f"{side}_{axis}": float(100 * (K[i, i] - Kt[i, i]) / Kt[i, i])
            for side, (K, Kt) in cams.items()
            for i, axis in enumerate(("fx", "fy"))
        },
        principal_point_error_px={
            f"{side}_{axis}": float(K[i, 2] - Kt[i, 2]) for side, (K, Kt) in cams.items() for i, axis in enumerate(("cx", "cy"))
        },
        baseline_m=float(np.linalg.norm(T)),
        baseline_true_m=truth.baseline_m,
        baseline_error_mm=float(1000 * (np.linalg.norm(T) - truth.baseline_m)),
        rotation_error_deg=float(np.degrees(rotation_angle(R_err))),
        distortion={"left": calib.left.D.tolist(), "right": calib.right.D.tolist()},
        distortion_true={"left": truth.D1.tolist(), "right": truth.D2.tolist()},
    )


def calibrate_underwater(
    out: Path, water: str = "coastal", views: int = 30, seed: int = 0, world: str = "pool"
) -> CalibrationReport:
    """Render, detect, calibrate; write the rig file, ROS camera_info files, report JSON and a picture to `out`."""
    board = BoardSpec()
    detections, truth, samples = capture(water, views, seed, world, board)
    pairs = [(l, r) for l, r in detections if l is not None and r is not None]
    left_only = [l for l, r in detections if l is not None and r is None]
    right_only = [r for l, r in detections if r is not None and l is None]
    log.info("board found in %d pairs, %d left only, %d right only", len(pairs), len(left_only), len(right_only))
    calib = calibrate_stereo(board, pairs, left_only, right_only, truth.size)
    # Board views fix the cameras relative to each other, not to the vehicle: keep the nominal mount.
    rig = StereoRig.from_calibration(
        truth.size, calib.left.K, calib.left.D, calib.right.K, calib.right.D, calib.R, calib.T, truth.T_vehicle_cam_left
    )
    out.mkdir(parents=True, exist_ok=True)
    rig.save(out / "maris_stereo.yaml")
    rig.write_camera_infos(out)
    report = compare(calib, truth, views)
    (out / "calibration_report.json").write_text(json.dumps(dataclasses.asdict(report), indent=2))
    if samples:
        cv2.imwrite(str(out / "views.png"), cv2.cvtColor(np.vstack(samples), cv2.COLOR_RGB2BGR))
    return report
