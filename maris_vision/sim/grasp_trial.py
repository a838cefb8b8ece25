"""One closed-loop grasp trial: physics, water, cameras, vision, filter, TPC mission, DCL, and the judge.

Rates (simulation time is the clock): physics 500 Hz (the world's 2 ms step), the dynamic control
layer 250 Hz, the kinematic layer (TPC) 25 Hz, the cameras 10 Hz. At each camera tick the stereo
pair is rendered in the trial's water and handed to the pose source; its answer reaches the filter
`vision_latency_s` later. The controller sees the navigation pose (the truth plus a seeded bias and
jitter, as a DVL/USBL filter gives), never the object's true pose.

The judge reads only the physics: success when the object has been at least 0.2 m above where it
lay for 5 s in a row. Also counted: joint-limit violations, contacts of the hull or arm links with
the seabed (fingertips closing under a pipe that lies on the floor are expected and reported
apart), and the largest roll/pitch during the approach. Every answer of the pose source is logged
with its error against the truth (symmetries allowed for), and the answers during lift and hold that
claim confidence (>= `CONFIDENT`) but miss the true pose by more than `IN_HAND_TOLERANCE` are counted:
a controller would act on them.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.control.pose_filter import PoseFilter, PoseMeasurement
from maris_vision.control.system import Y_DIM
from maris_vision.estimate import PoseEstimate
from maris_vision.geometry import invert_T, make_T, perturbed_pose
from maris_vision.objects.model import ObjectModel, load_object, symmetry_transforms
from maris_vision.perception.frame import LiveFrame
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.scene import DEFAULT_TARGET_XY_YAW
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import World, build_world, make_data
from maris_vision.rig import SIDES, StereoRig, rig_from_model
from maris_vision.robot import ARM_JOINTS, FINGER_JOINTS, UVMSModel
from maris_vision.sim.dcl import DynamicControlLayer
from maris_vision.sim.grasp_controller import HOLD_STATION
from maris_vision.sim.pose_sources import PoseSource
from maris_vision.sim.trial_video import TrialVideo
from maris_vision.sim.water_forces import Current, WaterForces

log = logging.getLogger(__name__)

DCL_EVERY = 2  # physics steps per DCL update (250 Hz at 2 ms)
KCL_EVERY = 20  # physics steps per TPC solve (25 Hz)
CAMERA_EVERY = 50  # physics steps per stereo frame (10 Hz)
LIFT_SUCCESS_M = 0.2
HOLD_SUCCESS_S = 5.0
GRASP_OBJECTS = ("pipe_orange", "pipe_grey")  # power-graspable along their axis
WATER_TRIAL_CLASSES = ("clear", "coastal", "turbid")
IN_HAND_ACTIONS = ("lift", "hold", "done")  # the mission's actions with the object in the closed hand
CONFIDENT = 0.5  # docs/protocol.md: a client acts on poses from this confidence
IN_HAND_TOLERANCE = (0.010, 5.0)  # m, deg: a confident pose during lift and hold must be this close to the truth


@dataclass(frozen=True)
class TrialSpec:
    """Everything random about one trial, drawn from (seed, index)."""

    index: int
    seed: int
    object_name: str
    water: str
    lighting: str
    object_ahead: tuple[float, float, float]  # (x, y, yaw) in the vehicle's heading frame
    current_max_m_s: float
    time_limit_s: float = 120.0
    vision_latency_s: float = 0.1
    nav_noise_m: float = 0.02
    nav_noise_deg: float = 0.5


def sample_trial(seed: int, index: int, water: str = "random", current_max_m_s: float = 0.3, objects=GRASP_OBJECTS) -> TrialSpec:
    """The seeded draw of trial `index`: object, its pose in the workspace, water, lighting, current."""
    rng = np.random.default_rng([seed, index, 60])
    water_class = str(rng.choice(WATER_TRIAL_CLASSES)) if water == "random" else water
    ahead = (float(rng.uniform(1.5, 2.0)), float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-np.pi, np.pi)))
    return TrialSpec(index=index, seed=seed, object_name=str(rng.choice(list(objects))), water=water_class,
                     lighting=str(rng.choice(["static", "dynamic"])), object_ahead=ahead, current_max_m_s=current_max_m_s)  # fmt: skip


def default_scene_trial(seed: int, water: str = "coastal", current_max_m_s: float = 0.3) -> TrialSpec:
    """The main job's trial: the default scene (the orange pipe lying in the middle of the view), static lighting."""
    rng = np.random.default_rng([seed, 0, 60])
    return TrialSpec(index=0, seed=seed, object_name="pipe_orange", water=water, lighting="static",
                     object_ahead=tuple(float(v) for v in DEFAULT_TARGET_XY_YAW), current_max_m_s=float(rng.uniform(0.0, current_max_m_s)))  # fmt: skip


@dataclass
class TrialLog:
    """Time series of one trial, for the report's plots (one row per TPC tick)."""

    t: list[float] = field(default_factory=list)
    vehicle_xyz: list[list[float]] = field(default_factory=list)
    ee_xyz: list[list[float]] = field(default_factory=list)
    object_xyz: list[list[float]] = field(default_factory=list)
    roll_pitch_deg: list[list[float]] = field(default_factory=list)
    pose_error_mm: list[float | None] = field(default_factory=list)  # filtered estimate vs truth, in the vehicle frame
    action: list[str] = field(default_factory=list)
    activations: list[dict[str, float]] = field(default_factory=list)
    vision: list[dict] = field(default_factory=list)  # per camera tick: t, action, state, confidence, error_mm, error_deg (None: no pose)


@dataclass
class TrialRecord:
    """The outcome of one trial."""

    spec: TrialSpec
    pose_source: str
    success: bool = False
    reason: str = ""
    time_to_grasp_s: float | None = None  # the gripper closed on the object for the last time
    time_to_success_s: float | None = None
    sim_time_s: float = 0.0
    joint_limit_violations: int = 0
    seabed_collisions: int = 0
    finger_floor_contacts: int = 0
    max_roll_pitch_approach_deg: float = 0.0
    vision_frames: int = 0
    vision_accepted: int = 0
    vision_refused: dict[str, int] = field(default_factory=dict)
    grasp_attempts: int = 0
    in_hand_frames: int = 0  # camera ticks during lift and hold
    in_hand_confident_wrong: int = 0  # of those, poses with confidence >= CONFIDENT beyond IN_HAND_TOLERANCE of the truth
    station_hold_s: float = 0.0  # time spent holding station because the poses were bad or missing
    last_fault: str = ""
    final_action: str = ""

    def summary(self) -> dict:
        """A JSON-ready dict."""
        out = asdict(self)
        out["spec"] = asdict(self.spec)
        return out


class GraspTrial:
    """A world, a robot and its controllers for one trial."""

    def __init__(self, spec: TrialSpec, pose_source: PoseSource, controller_factory, render: bool = True):
        """Build the world with the object in the workspace, the water, the renderer and the controllers."""
        self.spec = spec
        rng = np.random.default_rng([spec.seed, spec.index, 61])
        self.model_obj: ObjectModel = load_object(spec.object_name)
        self.world: World = build_world("pool", objects=[ObjectPlacement(self.model_obj, ahead=spec.object_ahead)], seed=spec.seed + spec.index)
        self.mj, self.data = self.world.model, make_data(self.world)
        self.robot = UVMSModel(self.world.robot_xml)
        self.rig: StereoRig = rig_from_model(self.world.robot_xml)
        water = load_water_class(spec.water).sample(rng)
        self.renderer = StereoRenderer(self.world, water, seed=spec.seed * 1009 + spec.index, lighting=spec.lighting) if render else None
        self.water = WaterForces(self.mj, self.world.robot_xml, Current.sample(rng, spec.current_max_m_s))
        self.dcl = DynamicControlLayer(self.mj, self.water)
        self.pose_source = pose_source
        self.controller = controller_factory(self.robot, self.model_obj)
        self.filter = PoseFilter(self.model_obj)
        self._symmetries = np.stack(symmetry_transforms(self.model_obj, n_continuous=360))
        self._nav_bias = rng.normal(0.0, 1.0, 6) * np.r_[[spec.nav_noise_m] * 3, [np.deg2rad(spec.nav_noise_deg)] * 3]
        self._nav_rng = np.random.default_rng([spec.seed, spec.index, 62])
        self._ids()

    def _ids(self) -> None:
        m = self.mj
        self.vehicle = m.body("vehicle").id
        self.object_body = m.body(self.world.objects[0].body_name).id
        self.arm_q = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self.finger_q = np.array([m.jnt_qposadr[m.joint(j).id] for j in FINGER_JOINTS])
        self.arm_range = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS]]
        robot_bodies = {b for b in range(m.nbody) if m.body_rootid[b] == self.vehicle}  # the vehicle roots the robot's tree
        fingers = {b for b in robot_bodies if m.body(b).name.startswith("finger_")}
        self._robot_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in robot_bodies - fingers}
        self._finger_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in fingers}
        self._floor_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == 0}
        self.grasp_site = m.site("grasp").id

    # -- what the robot knows ----------------------------------------------------------------------

    def T_world_vehicle_true(self) -> NDArray[np.float64]:
        """The vehicle's true pose (the judge's and the renderer's, not the controller's)."""
        return make_T(self.data.xmat[self.vehicle].reshape(3, 3), self.data.xpos[self.vehicle])

    def T_world_vehicle_nav(self) -> NDArray[np.float64]:
        """Navigation's estimate: the truth with a constant bias and a little jitter."""
        return perturbed_pose(self.T_world_vehicle_true(), self._nav_bias + self._nav_rng.normal(0.0, 0.1, 6) * np.abs(self._nav_bias))

    def joint_angles(self) -> dict[str, float]:
        """Arm and finger angles from the joint encoders."""
        names = ARM_JOINTS + FINGER_JOINTS
        values = np.concatenate([self.data.qpos[self.arm_q], self.data.qpos[self.finger_q]])
        return dict(zip(names, (float(v) for v in values), strict=True))

    def T_world_obj_true(self) -> NDArray[np.float64]:
        """The object's true pose."""
        return make_T(self.data.xmat[self.object_body].reshape(3, 3), self.data.xpos[self.object_body])

    # -- vision ------------------------------------------------------------------------------------

    def _camera_frame(self, index: int) -> tuple[LiveFrame, NDArray[np.float64], NDArray[np.float64]]:
        """Render the stereo pair now: the live frame, the true T_cam_obj and the navigation's T_world_cam."""
        rendered = self.renderer.render(self.data, frame_index=index)
        T_nav = self.T_world_vehicle_nav()
        robot = rendered.robot
        frame = LiveFrame({s: rendered.camera(s).rgb for s in SIDES}, int(robot.stamp_ns), tuple(robot.joint_names),
                          np.asarray(robot.joint_angles, float), T_nav)  # fmt: skip
        T_cam_obj = invert_T(rendered.camera("left").T_world_cam) @ self.T_world_obj_true()
        return frame, T_cam_obj, T_nav @ self.rig.T_vehicle_cam_left

    def _truth_frame(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Without rendering (ground-truth poses, no video): the true T_cam_obj and the navigation's T_world_cam."""
        T_world_cam_true = self.T_world_vehicle_true() @ self.rig.T_vehicle_cam_left
        return invert_T(T_world_cam_true) @ self.T_world_obj_true(), self.T_world_vehicle_nav() @ self.rig.T_vehicle_cam_left

    # -- the judge -----------------------------------------------------------------------------------

    def _contacts(self, record: TrialRecord) -> None:
        for c in self.data.contact[: self.data.ncon]:
            pair = {c.geom1, c.geom2}
            if pair & self._floor_geoms:
                if pair & self._robot_geoms:
                    record.seabed_collisions += 1
                elif pair & self._finger_geoms:
                    record.finger_floor_contacts += 1

    def roll_pitch_deg(self) -> tuple[float, float]:
        """The vehicle's true roll and pitch."""
        R = self.data.xmat[self.vehicle].reshape(3, 3)
        return float(np.degrees(np.arctan2(R[2, 1], R[2, 2]))), float(np.degrees(-np.arcsin(np.clip(R[2, 0], -1, 1))))

    # -- the loop ------------------------------------------------------------------------------------

    def run(self, video: Path | None = None) -> tuple[TrialRecord, TrialLog]:
        """Run the trial to success or its time limit; the record and the time series."""
        spec, m, d = self.spec, self.mj, self.data
        record, series = TrialRecord(spec, self.pose_source.name), TrialLog()
        self.pose_source.start_trial(self.model_obj)
        writer = TrialVideo(self, video) if video is not None else None
        z_rest = float(self.T_world_obj_true()[2, 3])
        pending: list[tuple[float, PoseMeasurement]] = []
        ydot, gripper, output = np.zeros(Y_DIM), "open", None
        lifted_since, frame_index, approach = None, 0, True
        try:
            for k in range(round(spec.time_limit_s / m.opt.timestep)):
                t = float(d.time)
                if k % CAMERA_EVERY == 0:
                    answer, T_world_cam = self._vision(frame_index, writer, output, record, series)
                    frame_index += 1
                    record.vision_frames += 1
                    pending.append((t + spec.vision_latency_s, PoseMeasurement(t, T_world_cam, answer)))
                if k % KCL_EVERY == 0:
                    for _, measurement in [p for p in pending if p[0] <= t + 1e-9]:
                        refused = self.filter.update(t, measurement)
                        if refused is not None:
                            key = refused.split(" ")[0]
                            record.vision_refused[key] = record.vision_refused.get(key, 0) + 1
                    pending = [p for p in pending if p[0] > t + 1e-9]
                    T_nav = self.T_world_vehicle_nav()
                    output = self.controller.step(t, T_nav, self.joint_angles(), self.filter, KCL_EVERY * m.opt.timestep)
                    ydot = output.ydot
                    if output.gripper != gripper and output.gripper == "close":
                        record.grasp_attempts += 1
                        record.time_to_grasp_s = t
                    gripper = output.gripper
                    if output.action == HOLD_STATION:
                        record.station_hold_s += KCL_EVERY * m.opt.timestep
                        record.last_fault = output.flags.get("fault", "")
                    approach = approach and output.action in ("approach", "search", "descend")
                    self._observe(record, series, t, approach, output, T_nav)
                if k % DCL_EVERY == 0:
                    self.dcl.update(m, d, ydot, DCL_EVERY * m.opt.timestep)
                    self.dcl.gripper.command(d, self.controller.finger_targets(gripper))
                self.water.apply(m, d)
                mujoco.mj_step(m, d)
                if self.T_world_obj_true()[2, 3] - z_rest >= LIFT_SUCCESS_M:
                    lifted_since = t if lifted_since is None else lifted_since
                    if t - lifted_since >= HOLD_SUCCESS_S:
                        record.success, record.time_to_success_s = True, t
                        break
                else:
                    lifted_since = None
        finally:
            if writer is not None:
                writer.close()
        record.sim_time_s = float(d.time)
        record.vision_accepted = self.filter.accepted
        record.final_action = "" if output is None else output.action
        if not record.success:
            record.reason = f"time limit {spec.time_limit_s:.0f} s reached in action {record.final_action!r}"
        return record, series

    def _vision(self, index: int, writer, output, record: TrialRecord, series: TrialLog) -> tuple[PoseEstimate, NDArray[np.float64]]:
        """One camera tick: render (unless ground truth needs no images), ask the pose source, log its answer against the truth."""
        if self.renderer is None:
            T_cam_obj, T_world_cam = self._truth_frame()
            answer = self.pose_source.answer(None, T_cam_obj)
        else:
            frame, T_cam_obj, T_world_cam = self._camera_frame(index)
            answer = self.pose_source.answer(frame, T_cam_obj)
            if writer is not None:
                writer.add(frame, answer, output)
        action = "" if output is None else output.action
        error = None if answer.T_cam_left_obj is None else self.pose_error(answer.T_cam_left_obj, T_cam_obj)
        series.vision.append({"t": round(float(self.data.time), 3), "action": action, "state": answer.state,
                              "confidence": round(float(answer.confidence), 3),
                              "error_mm": None if error is None else round(1e3 * error[0], 1),
                              "error_deg": None if error is None else round(error[1], 2)})  # fmt: skip
        if action in IN_HAND_ACTIONS:
            record.in_hand_frames += 1
            wrong = error is None or not np.all(np.isfinite(error)) or error[0] > IN_HAND_TOLERANCE[0] or error[1] > IN_HAND_TOLERANCE[1]
            record.in_hand_confident_wrong += int(answer.confidence >= CONFIDENT and wrong)
        return answer, T_world_cam

    def pose_error(self, T_est: NDArray[np.float64], T_true: NDArray[np.float64]) -> tuple[float, float]:
        """(translation m, rotation deg) of an estimate against the true pose, the nearest of the object's symmetric equivalents.

        A continuous symmetry is taken in 1 deg steps, so the rotation error is at most half a degree high."""
        T_est = np.asarray(T_est, float)
        if not np.all(np.isfinite(T_est)):
            return float("inf"), float("inf")
        T_equivalent = np.asarray(T_true, float) @ self._symmetries  # (n,4,4)
        cos = (np.einsum("nji,jk->nik", T_equivalent[:, :3, :3], T_est[:3, :3]).trace(axis1=1, axis2=2) - 1.0) / 2.0
        rotation = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        translation = np.linalg.norm(T_equivalent[:, :3, 3] - T_est[:3, 3], axis=1)
        best = np.lexsort((translation, rotation))[0]  # the nearest orientation, then the nearest position
        return float(translation[best]), float(rotation[best])

    def _observe(self, record: TrialRecord, series: TrialLog, t: float, approach: bool, output, T_nav: NDArray[np.float64]) -> None:
        """Counters and the time series at a TPC tick (the estimate's error is relative to the vehicle, as the controller uses it)."""
        q = self.data.qpos[self.arm_q]
        record.joint_limit_violations += int(np.sum((q < self.arm_range[:, 0] - 1e-3) | (q > self.arm_range[:, 1] + 1e-3)))
        self._contacts(record)
        roll, pitch = self.roll_pitch_deg()
        if approach:
            record.max_roll_pitch_approach_deg = max(record.max_roll_pitch_approach_deg, abs(roll), abs(pitch))
        T_true = self.T_world_obj_true()
        estimate = self.filter.T_world_obj
        series.t.append(round(t, 3))
        series.vehicle_xyz.append([round(float(v), 4) for v in self.data.xpos[self.vehicle]])
        series.ee_xyz.append([round(float(v), 4) for v in self.data.site_xpos[self.grasp_site]])
        series.object_xyz.append([round(float(v), 4) for v in T_true[:3, 3]])
        series.roll_pitch_deg.append([round(roll, 2), round(pitch, 2)])
        if estimate is None:
            series.pose_error_mm.append(None)
        else:
            seen = invert_T(T_nav) @ estimate[:, 3]
            true = invert_T(self.T_world_vehicle_true()) @ T_true[:, 3]
            series.pose_error_mm.append(round(1e3 * float(np.linalg.norm(seen[:3] - true[:3])), 1))
        series.action.append(output.action)
        series.activations.append({k: round(float(v), 3) for k, v in output.activations.items()})

    def close(self) -> None:
        """Release the renderer."""
        if self.renderer is not None:
            self.renderer.close()
