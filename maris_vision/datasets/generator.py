"""`maris dataset generate`: render a spec's scenes into a BOP-stereo dataset, resumably, in parallel.

A scene is an intervention sequence: the vehicle approaches its target from the far end of the
spec's range to the near end, heading at it with a seeded offset, while the arm swings into the
view and back, its gripper passing between the cameras and the object so that it covers part of
the object's silhouette (never more than the spec allows: the arm is moved aside, or stowed, when
it would). Everything in scene i is drawn from the generator seeded with [spec.seed, i], so a scene
is identical whether it is rendered first, last, alone or by another worker. With the spec's
`domain_randomisation` on, a scene also draws the look of its site from [spec.seed, i, 7]
(`render.domain_randomisation`), recorded in its scene_robot.json.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from maris_vision.datasets import bop
from maris_vision.datasets.parallel import run_jobs
from maris_vision.datasets.spec import DatasetSpec, load_spec
from maris_vision.errors import MarisError
from maris_vision.geometry import (
    invert_T,
    make_T,
    perturbed_pose,
    quat_wxyz_from_matrix,
    rotation_about_axis,
)
from maris_vision.objects.model import ObjectModel, load_object
from maris_vision.render.domain_randomisation import (
    DomainRandomisation,
    apply_to_water,
    apply_to_world,
    draw_randomisation,
)
from maris_vision.render.geom_groups import OBJECT_GROUP
from maris_vision.render.placement import ObjectPlacement, PlacementError
from maris_vision.render.stereo import StereoFrame, StereoRenderer, arm_mask
from maris_vision.render.water import load_water_class
from maris_vision.render.world import World, build_world, make_data, set_joint_angles, vehicle_lamps
from maris_vision.rig import SIDES, rig_from_model
from maris_vision.robot import ARM_JOINTS, STOWED_POSTURE, UVMSModel

log = logging.getLogger(__name__)

TARGET_AHEAD_M = 2.0  # where the target lies ahead of the world's default vehicle pose
HEADING_OFFSET_DEG = 15.0  # the approach heads at the target within this many degrees
ARM_ATTEMPTS = 4  # gripper placements tried per frame before the arm is stowed
# Worlds drawn per scene for its target: where the target does not fit at the plan's draw, the world
# seed and heading are drawn again from the scene's seed (docs/decisions.md: "A dataset target that
# does not fit is redrawn from the scene's seed").
TARGET_ATTEMPTS = 20
OPEN_FINGERS = {f"finger_{f}_j1": -0.3 for f in "abc"} | {f"finger_{f}_j2": 0.3 for f in "abc"}


@dataclass(frozen=True)
class ScenePlan:
    """What one scene shows, drawn from its seed before anything is rendered."""

    scene_id: int
    object_name: str
    world: str
    water: str
    lighting: str
    world_seed: int
    heading_offset_rad: float
    distances_m: NDArray[np.float64]  # camera-to-target range per frame
    arm_phase: NDArray[np.float64]  # 0 stowed .. 1 fully in view, per frame
    arm_side: float  # +1 or -1: the side of the line of sight the gripper sweeps from


def plan_scene(spec: DatasetSpec, scene_id: int) -> ScenePlan:
    """The seeded plan of scene `scene_id`; water, lighting and world cycle so every combination gets its share.

    Water varies fastest, then lighting, then world: any len(water) x len(lighting) x len(worlds)
    consecutive scenes hold each combination once.
    """
    rng = np.random.default_rng([spec.seed, scene_id])
    near, far = spec.distance_m
    n = spec.frames_per_scene
    start = rng.uniform(0.5 * (near + far), far)
    end = rng.uniform(near, 0.5 * (near + far))
    # The arm enters after a seeded delay and leaves before the end: a smooth bump over the sequence.
    t = np.linspace(0.0, 1.0, n)
    centre, width = rng.uniform(0.35, 0.65), rng.uniform(0.25, 0.45)
    phase = np.clip(1.5 * np.cos(np.clip((t - centre) / width, -1, 1) * np.pi / 2) ** 2, 0.0, 1.0)
    return ScenePlan(
        scene_id=scene_id,
        object_name=spec.objects[scene_id % len(spec.objects)],
        water=spec.water[scene_id % len(spec.water)],
        lighting=spec.lighting[(scene_id // len(spec.water)) % len(spec.lighting)],
        world=spec.worlds[(scene_id // (len(spec.water) * len(spec.lighting))) % len(spec.worlds)],
        world_seed=int(rng.integers(2**31)),
        heading_offset_rad=float(np.deg2rad(rng.uniform(-HEADING_OFFSET_DEG, HEADING_OFFSET_DEG))),
        distances_m=np.linspace(start, end, n),
        arm_phase=phase,
        arm_side=float(rng.choice([-1.0, 1.0])),
    )


def vehicle_pose_for_range(
    T_world_obj: NDArray, T_vehicle_cam: NDArray, distance: float, heading: float
) -> NDArray[np.float64]:
    """A level vehicle pose, heading `heading` (rad), whose left camera's optical axis hits the target at `distance`."""
    R = rotation_about_axis([0, 0, 1], heading)
    axis_world = R @ T_vehicle_cam[:3, 2]
    camera = T_world_obj[:3, 3] - distance * axis_world
    return make_T(R, camera - R @ T_vehicle_cam[:3, 3])


def navigation_pose(T_true: NDArray, rng: np.random.Generator, bias: NDArray, sigma_m: float, sigma_deg: float) -> NDArray:
    """What navigation reports: the true pose with a scene-constant bias and per-frame jitter."""
    jitter = rng.normal(0.0, 1.0, 6) * np.r_[[sigma_m * 0.3] * 3, [np.deg2rad(sigma_deg) * 0.3] * 3]
    return perturbed_pose(T_true, bias + jitter)


class SceneRenderer:
    """Renders the frames of one planned scene: world, poses, arm, images and ground truth."""

    def __init__(self, spec: DatasetSpec, plan: ScenePlan):
        self.spec, self.plan = spec, plan
        self.object = load_object(plan.object_name)
        self.world: World = target_world(spec, plan, self.object)
        params = load_water_class(plan.water).sample(np.random.default_rng([spec.seed, plan.scene_id, 2]))
        self.randomisation: DomainRandomisation | None = None
        exposure = 1.0
        if spec.domain_randomisation:
            m = self.world.model
            lamp_dirs = m.light_dir[vehicle_lamps(m)]
            self.randomisation = draw_randomisation(np.random.default_rng([spec.seed, plan.scene_id, 7]), lamp_dirs)
            apply_to_world(self.randomisation, self.world)
            params, exposure = apply_to_water(self.randomisation, params), self.randomisation.exposure
        self.data = make_data(self.world)
        self.robot = UVMSModel(self.world.robot_xml)
        self.rig = rig_from_model(self.world.robot_xml)
        self.water = params
        seed = spec.seed * 100003 + plan.scene_id
        self.renderer = StereoRenderer(self.world, params, seed=seed, lighting=plan.lighting, exposure=exposure)
        m = self.world.model
        self._root_q = m.jnt_qposadr[m.joint("vehicle_root").id]
        self._body = m.body(self.world.objects[0].body_name).id

    def close(self) -> None:
        """Release the renderer."""
        self.renderer.close()

    def T_world_obj(self) -> NDArray[np.float64]:
        """The target's world pose (it rests; the scene is kinematic)."""
        return make_T(self.data.xmat[self._body].reshape(3, 3), self.data.xpos[self._body])

    def frame(self, index: int) -> tuple[StereoFrame, NDArray, dict]:
        """Render frame `index`: (stereo frame, true vehicle pose, per-camera ground truth)."""
        plan = self.plan
        T_world_obj = self.T_world_obj()
        to_target = T_world_obj[:3, 3] - self.world.vehicle_pose[:3, 3]
        heading = float(np.arctan2(to_target[1], to_target[0])) + plan.heading_offset_rad
        T_world_vehicle = vehicle_pose_for_range(T_world_obj, self.rig.T_vehicle_cam_left, plan.distances_m[index], heading)
        self._set_vehicle(T_world_vehicle)
        self.data.time = index / self.spec.camera_rate_hz
        for attempt in range(ARM_ATTEMPTS + 1):
            posture = self._arm_posture(T_world_vehicle, T_world_obj, plan.arm_phase[index], attempt)
            set_joint_angles(self.world.model, self.data, posture | OPEN_FINGERS)
            frame = self.renderer.render(self.data, frame_index=index)
            truth = self._ground_truth(frame, T_world_obj)
            if truth["left"]["occlusion"] <= self.spec.arm_occlusion[1] + 1e-9:
                break
        return frame, T_world_vehicle, truth

    def _set_vehicle(self, T_world_vehicle: NDArray) -> None:
        q = self._root_q
        self.data.qpos[q : q + 3] = T_world_vehicle[:3, 3]
        self.data.qpos[q + 3 : q + 7] = quat_wxyz_from_matrix(T_world_vehicle[:3, :3])
        mujoco.mj_forward(self.world.model, self.data)

    def _arm_posture(self, T_world_vehicle: NDArray, T_world_obj: NDArray, phase: float, attempt: int) -> dict[str, float]:
        """Stowed at phase 0 and on the last attempt; otherwise the gripper on the line of sight, pushed
        sideways by attempt so that it covers less of the object."""
        if phase <= 0.05 or attempt == ARM_ATTEMPTS:
            return dict(STOWED_POSTURE)
        T_world_cam = T_world_vehicle @ self.rig.T_vehicle_cam_left
        camera, target = T_world_cam[:3, 3], T_world_obj[:3, 3]
        sideways = T_world_cam[:3, 0] * self.plan.arm_side
        # Between camera and object, two thirds of the way; off the line by an amount that shrinks with phase.
        offset = (1.0 - phase) * 0.4 + 0.08 * attempt
        point = camera + 0.66 * (target - camera) + offset * sideways
        q0 = self.robot.q_from_state(T_world_vehicle, STOWED_POSTURE)
        q, _ = self.robot.reach(q0, "grasp", point)
        return {j: float(q[self.robot.joint_q_index(j)]) for j in ARM_JOINTS}

    def _ground_truth(self, frame: StereoFrame, T_world_obj: NDArray) -> dict:
        truth = {}
        k = self.world.objects[0].k
        for side in SIDES:
            cam = frame.camera(side)
            T_cam_obj = invert_T(cam.T_world_cam) @ T_world_obj
            visib = cam.labels == k
            # The full silhouette from the same rasteriser, objects alone: consistent pixel for pixel.
            full = self.renderer.silhouette_labels(self.data, side, (OBJECT_GROUP,)) == k
            occlusion = 1.0 - visib.sum() / full.sum() if full.any() else 1.0
            truth[side] = {
                "T_cam_obj": T_cam_obj,
                "mask_visib": visib,
                "mask_all": full,
                "mask_arm": arm_mask(cam.labels),
                "occlusion": float(occlusion),
            }
        return truth


def target_world(spec: DatasetSpec, plan: ScenePlan, target: ObjectModel) -> World:
    """The scene's world with its target `TARGET_AHEAD_M` ahead, at a seeded heading.

    The plan's world seed and the heading drawn from [seed, scene, 1] come first, so every scene
    that fits at that draw is what it always was; where the target does not fit (PlacementError),
    both are drawn again from [seed, scene, 5], at most `TARGET_ATTEMPTS` worlds in all.
    """
    world_seed = plan.world_seed
    heading = float(np.deg2rad(np.random.default_rng([spec.seed, plan.scene_id, 1]).uniform(-180, 180)))
    redraws = np.random.default_rng([spec.seed, plan.scene_id, 5])
    for attempt in range(TARGET_ATTEMPTS):
        try:
            return build_world(plan.world, objects=[ObjectPlacement(target, ahead=(TARGET_AHEAD_M, 0.0, heading))], seed=world_seed)
        except PlacementError as exc:
            last = exc
            log.info("scene %d, world %d of %d: %s", plan.scene_id, attempt + 1, TARGET_ATTEMPTS, exc.problem)
            world_seed, heading = int(redraws.integers(2**31)), float(redraws.uniform(-np.pi, np.pi))
    raise MarisError(
        f"scene {plan.scene_id}: no place for its target {plan.object_name} {TARGET_AHEAD_M:.1f} m ahead in "
        f"{TARGET_ATTEMPTS} worlds drawn from the seed (the last: {last.problem})",
        last.path,
    )


def render_scene(spec: DatasetSpec, scene_id: int, out_dir: Path) -> int:
    """Render and write one scene (a fresh start if it was left unfinished); returns its frame count."""
    plan = plan_scene(spec, scene_id)
    scene = SceneRenderer(spec, plan)
    rng = np.random.default_rng([spec.seed, scene_id, 4])
    bias = rng.normal(0.0, 1.0, 6) * np.r_[[spec.nav_noise_m] * 3, [np.deg2rad(spec.nav_noise_deg)] * 3]
    writer = bop.SceneWriter(
        out_dir,
        spec.split,
        scene_id,
        water=_water_record(scene),
        lighting=plan.lighting,
        # A spec of one world says it; a world list's scenes each record theirs.
        world=None if isinstance(spec.world, str) else plan.world,
        randomisation=None if scene.randomisation is None else scene.randomisation.record(),
    )
    try:
        for index in range(spec.frames_per_scene):
            frame, T_true, truth = scene.frame(index)
            annotations = {
                side: bop.FrameAnnotation(
                    T_cam_world=invert_T(frame.camera(side).T_world_cam),
                    K=scene.rig.K(side),
                    obj_ids=[1 + spec.objects.index(plan.object_name)],
                    T_cam_obj=[truth[side]["T_cam_obj"]],
                    mask_visib=[truth[side]["mask_visib"]],
                    mask_all=[truth[side]["mask_all"]],
                    mask_arm=truth[side]["mask_arm"],
                )
                for side in SIDES
            }
            robot = {
                "stamp_ns": frame.robot.stamp_ns,
                "joint_names": list(frame.robot.joint_names),
                "joint_angles": frame.robot.joint_angles.tolist(),
                "T_world_vehicle_nav": navigation_pose(T_true, rng, bias, spec.nav_noise_m, spec.nav_noise_deg),
                "T_world_vehicle_true": T_true,
                "arm_occlusion": {side: truth[side]["occlusion"] for side in SIDES},
            }
            writer.add_frame(
                index,
                rgb={side: frame.camera(side).rgb for side in SIDES},
                depth={side: frame.camera(side).depth for side in SIDES},
                annotations=annotations,
                robot=robot,
            )
        writer.finish()
    finally:
        scene.close()
    return spec.frames_per_scene


def _water_record(scene: SceneRenderer) -> dict:
    params = asdict(scene.water)
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in params.items()}


def _worker(spec_path: str, scene_id: int, out_dir: str) -> int:
    return render_scene(load_spec(spec_path), scene_id, Path(out_dir))


def generate(spec_path: str | Path, out_dir: str | Path, workers: int = 1, ray_address: str | None = None) -> int:
    """Render every unfinished scene of a spec into `out_dir`; returns the number of scenes rendered now.

    Scenes run in this process (`workers` 1), in a pool of `workers` processes, or as tasks on a
    Ray cluster (`ray_address`: an address, "auto", or "local" to start one on this machine).
    """
    spec, out_dir = load_spec(spec_path), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bop.write_rig(out_dir, rig_from_model())
    bop.write_models(out_dir, [load_object(obj) for obj in spec.objects])
    todo = [s for s in range(spec.scenes) if not bop.scene_is_done(out_dir, spec.split, s)]
    log.info("%d of %d scenes to render (%d already done)", len(todo), spec.scenes, spec.scenes - len(todo))
    progress = tqdm(total=len(todo) * spec.frames_per_scene, desc=f"dataset {spec.name}", unit="frame")
    jobs = [(str(spec_path), s, str(out_dir.resolve())) for s in todo]
    for frames in run_jobs(_worker, jobs, workers, ray_address):
        progress.update(frames)
    progress.close()
    return len(todo)

