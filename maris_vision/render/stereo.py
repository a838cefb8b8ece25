"""The stereo renderer: both cameras' raw (turbid, distorted) images with exact ground truth.

One `render` call returns, for the left and right camera, the raw RGB as the camera sees it (water
image formation on the clean MuJoCo render, then lens distortion), planar depth in metres and an
instance segmentation, all in the raw (distorted) image geometry, plus a snapshot of the robot.

Segmentation labels: 0 is the static world (floor, walls, clutter), k >= 1 is the k-th object of
the world, and ROBOT_LABEL_BASE + i is the i-th body of the robot in `UVMSModel.link_names` order
(i = 0 is the vehicle hull; arm and gripper links follow).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.colour import linear_to_srgb_u8, srgb_to_linear
from maris_vision.errors import MarisError
from maris_vision.geometry import invert_T, make_T, optical_from_mjcam, transform_points
from maris_vision.render.camera import CameraRenderer, CleanImages
from maris_vision.render.lens import DistortionMaps
from maris_vision.render.lights import SpotLight, SunRays, dynamic_light_state
from maris_vision.render.marine_snow import SNOW_VOLUME_VEHICLE, MarineSnow, sample_marine_snow
from maris_vision.render.sensor_noise import SensorNoise
from maris_vision.render.water import WaterParams
from maris_vision.render.water_imaging import WaterImaging
from maris_vision.render.world import World, vehicle_lamps
from maris_vision.rig import SIDES, StereoRig, rig_from_model
from maris_vision.robot import ARM_JOINTS, FINGER_JOINTS, UVMSModel

ROBOT_LABEL_BASE = 1000
LIGHTING_MODES = ("static", "dynamic")


@dataclass
class RobotSnapshot:
    """The robot at the instant of rendering: the true vehicle pose, joint angles (arm then fingers), stamp.

    Ground truth from the simulation, not a navigation estimate; the wire message the service
    receives is `service.protocol.RobotState`.
    """

    T_world_vehicle: NDArray[np.float64]
    joint_names: tuple[str, ...]
    joint_angles: NDArray[np.float64]
    stamp_ns: int


@dataclass
class CameraFrame:
    """One camera's raw image and its ground truth, in the raw (distorted) image geometry."""

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]  # planar z (m); inf where nothing is seen
    labels: NDArray[np.int32]  # see the module docstring
    T_world_cam: NDArray[np.float64]  # optical frame


@dataclass
class StereoFrame:
    """Left and right camera frames rendered at the same instant, with the robot at that instant."""

    left: CameraFrame
    right: CameraFrame
    robot: RobotSnapshot
    time_s: float

    def camera(self, side: str) -> CameraFrame:
        """The frame of 'left' or 'right'."""
        if side not in SIDES:
            raise ValueError(f"side must be one of {SIDES}, not {side!r}")
        return self.left if side == "left" else self.right


def geom_labels(model: mujoco.MjModel, world: World, robot: UVMSModel) -> NDArray[np.int32]:
    """Segmentation label of every model geom (static world 0, objects k, robot bodies 1000 + i)."""
    body_label = {name: ROBOT_LABEL_BASE + i for i, name in enumerate(robot.link_names)}
    body_label.update({inst.body_name: inst.k for inst in world.objects})
    labels = np.zeros(model.ngeom + 1, dtype=np.int32)  # the extra last entry labels "no geom" (-1)
    for g in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g])
        labels[g] = body_label.get(body, 0)
    return labels


def arm_mask(labels: NDArray[np.int32]) -> NDArray[np.bool_]:
    """Pixels of the arm and gripper (every robot body but the vehicle hull)."""
    return labels > ROBOT_LABEL_BASE


class StereoRenderer:
    """Renders the world's stereo pair with water optics and lens distortion, deterministically from a seed."""

    def __init__(
        self,
        world: World,
        water: WaterParams | None,
        seed: int = 0,
        lighting: str = "static",
        depth_below_surface_m: float = 10.0,
        msaa_samples: int = 0,
        lens_psf_sigma_px: float = 0.6,
        exposure: float = 1.0,
    ):
        """`exposure` is the camera's gain on the light reaching the sensor (a longer shutter or a
        wider aperture), applied before the sensor noise. `msaa_samples` antialiases MuJoCo's colour pass, expensive on a software GL renderer; by
        default edges are softened by the lens point-spread function instead, a Gaussian of
        `lens_psf_sigma_px`, as a real camera's optics do (docs/decisions.md: Edges softened by the
        lens PSF, not by MSAA)."""
        if lighting not in LIGHTING_MODES:
            raise ValueError(f"lighting must be one of {LIGHTING_MODES}, not {lighting!r}")
        if not exposure > 0:
            raise ValueError(f"exposure must be positive, got {exposure}")
        self.exposure = exposure
        self.world, self.water, self.seed, self.lighting = world, water, seed, lighting
        self.depth_below_surface_m = depth_below_surface_m
        self.model = world.model
        self.model.vis.quality.offsamples = msaa_samples
        self.lens_psf_sigma_px = lens_psf_sigma_px
        self.rig: StereoRig = rig_from_model(world.robot_xml)
        self.robot = UVMSModel(world.robot_xml)
        width, height = self.rig.size
        self._joint_qpos = np.array([self.model.jnt_qposadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ARM_JOINTS + FINGER_JOINTS])
        self._vehicle_body = self._id(mujoco.mjtObj.mjOBJ_BODY, "vehicle")
        self._labels = geom_labels(self.model, world, self.robot)
        self._lens = {side: DistortionMaps.from_camera(self.rig.K(side), self.rig.D(side), width, height) for side in SIDES}
        self._imaging = {side: WaterImaging(self.rig.K(side), width, height) for side in SIDES}
        self._sensor = SensorNoise()
        # GL context and thread last: nothing above can fail after they exist.
        self._camera = CameraRenderer(self.model, width, height)
        self._camera_ids = {side: self._camera.camera_id(f"cam_{side}") for side in SIDES}
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="stereo-post")
        self._light_ids = vehicle_lamps(self.model)
        self._light_pos0 = self.model.light_pos.copy()
        self._light_dir0 = self.model.light_dir.copy()

    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        """Index of a named robot element in the world model; a clear error naming the robot file if absent."""
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise MarisError(f"robot model has no {kind.name.removeprefix('mjOBJ_').lower()} named {name!r}", self.world.robot_xml)
        return index

    def __enter__(self) -> StereoRenderer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def render(self, data: mujoco.MjData, frame_index: int = 0) -> StereoFrame:
        """Render both cameras for the state in `data`; `frame_index` keys every random draw."""
        rng = np.random.default_rng([self.seed, frame_index])
        gain = self._apply_dynamic_lighting(data)
        T_world_vehicle = make_T(data.xmat[self._vehicle_body].reshape(3, 3), data.xpos[self._vehicle_body])
        snow = None
        if self.water is not None:
            snow = sample_marine_snow(rng, self.water, volume=self._snow_volume())
        # Each camera's post-processing (numpy/cv2, which release the GIL) overlaps the next camera's
        # GL render; every camera gets its own child generator so the bytes do not depend on timing.
        cam_rngs = dict(zip(SIDES, rng.spawn(len(SIDES))))
        # The worker gets plain arrays only, never `data` (the caller may step it once render returns).
        pending = []
        try:
            for side in SIDES:
                clean = self.render_clean(data, side)
                T_world_cam = self.camera_pose(data, side)
                T_cam_world = invert_T(T_world_cam)
                lights = [self._spotlight_in_camera(data, i, T_cam_world) for i in self._light_ids]
                job = (side, clean, T_world_cam, T_world_vehicle, lights, cam_rngs[side], snow, gain, float(data.time))
                pending.append(self._pool.submit(self._finish_camera, *job))
        finally:
            wait(pending)  # no job may outlive this call, even when one failed
        left, right = (job.result() for job in pending)
        robot = RobotSnapshot(
            T_world_vehicle=T_world_vehicle,
            joint_names=ARM_JOINTS + FINGER_JOINTS,
            joint_angles=data.qpos[self._joint_qpos].copy(),
            stamp_ns=int(round(data.time * 1e9)),
        )
        return StereoFrame(left=left, right=right, robot=robot, time_s=float(data.time))

    def _finish_camera(
        self,
        side: str,
        clean: CleanImages,
        T_world_cam: NDArray[np.float64],
        T_world_vehicle: NDArray[np.float64],
        lights: list[SpotLight],
        rng: np.random.Generator,
        snow: MarineSnow | None,
        gain: float,
        time_s: float,
    ) -> CameraFrame:
        """Water, lens and noise on one camera's clean render (runs in the post-processing thread)."""
        labels = self._labels[clean.geom_id]
        if self.water is None:
            light = srgb_to_linear(clean.rgb)
        else:
            T_cam_world = invert_T(T_world_cam)
            snow_cam = None if snow is None else snow.transformed(T_cam_world @ T_world_vehicle)
            sun = None
            if self.lighting == "dynamic":
                down_cam = T_cam_world[:3, :3] @ np.array([0.0, 0.0, -1.0])
                sun = SunRays(self.depth_below_surface_m, t=time_s, seed=self.seed, down_cam=tuple(down_cam))
            light = self._imaging[side].apply(
                clean.rgb, clean.depth, self.water, lights, snow=snow_cam, light_gain=gain, sun=sun
            )
        # Lens blur and resampling mix light, so they run in linear RGB; noise is added on the
        # sensor's pixels, after the lens; the one quantisation, to 8-bit sRGB, comes last.
        lens = self._lens[side]
        if self.lens_psf_sigma_px > 0:
            light = cv2.GaussianBlur(light, (0, 0), self.lens_psf_sigma_px)
        light = lens.apply(light, "linear")
        if self.exposure != 1.0:
            light *= np.float32(self.exposure)
        if self.water is not None:
            light = self._sensor.apply(light, rng)
        return CameraFrame(
            rgb=linear_to_srgb_u8(light),
            depth=lens.apply(clean.depth, "nearest"),
            labels=lens.apply(labels, "nearest"),
            T_world_cam=T_world_cam,
        )

    def silhouette_labels(self, data: mujoco.MjData, side: str, geom_groups: tuple[int, ...]) -> NDArray[np.int32]:
        """Labels of the geoms in `geom_groups` alone, nothing occluding them, in the raw image geometry."""
        geom_id = self._camera.render_segmentation(data, self._camera_ids[side], geom_groups)
        return self._lens[side].apply(self._labels[geom_id], "nearest")

    def _snow_volume(self) -> NDArray[np.float64]:
        """The marine-snow box clipped to where particles can still be seen from the cameras.

        A particle at range r shows with contrast exp(-beta_D r); past 5 / mean(beta_D) it is
        below 1 % and drawing it is wasted work, most of all in murky water (docs/decisions.md:
        Marine snow clipped to where it can be seen).
        """
        low, high = np.array(SNOW_VOLUME_VEHICLE, dtype=float)
        reach = 5.0 / float(np.mean(self.water.beta_D))
        camera = self.rig.T_vehicle_cam_left[:3, 3]
        return np.array([np.maximum(low, camera - reach), np.minimum(high, camera + reach)])

    def render_clean(self, data: mujoco.MjData, side: str) -> CleanImages:
        """MuJoCo's pinhole render of one camera, before water and lens (the benchmark's baseline)."""
        return self._camera.render(data, self._camera_ids[side])

    def camera_pose(self, data: mujoco.MjData, side: str) -> NDArray[np.float64]:
        """World pose of a camera's optical frame for the state in `data` (after mj_forward)."""
        cam = self._camera_ids[side]
        return optical_from_mjcam(make_T(data.cam_xmat[cam].reshape(3, 3), data.cam_xpos[cam]))

    def _spotlight_in_camera(self, data: mujoco.MjData, light_id: int, T_cam_world: NDArray[np.float64]) -> SpotLight:
        """A vehicle lamp as the water model's SpotLight, in a camera's optical frame."""
        position = transform_points(T_cam_world, data.light_xpos[light_id])[0]
        direction = T_cam_world[:3, :3] @ data.light_xdir[light_id]
        return SpotLight(
            position=position,
            direction=direction / np.linalg.norm(direction),
            cutoff_deg=float(self.model.light_cutoff[light_id]),
            exponent=float(self.model.light_exponent[light_id]),
            # MuJoCo's diffuse colour over its attenuation at 1 m: the radiance of a white surface there.
            intensity=float(np.mean(self.model.light_diffuse[light_id]) / np.sum(self.model.light_attenuation[light_id])),
            attenuation=tuple(float(a) for a in self.model.light_attenuation[light_id]),
        )

    def _apply_dynamic_lighting(self, data: mujoco.MjData) -> float:
        """Move and flicker the vehicle lamps (dynamic mode); returns the image gain of the flicker."""
        if self.lighting != "dynamic":
            return 1.0
        gains = []
        for k, i in enumerate(self._light_ids):
            gain, dpos, ddir = dynamic_light_state(self.seed * 1000 + k, float(data.time))
            gains.append(gain)
            self.model.light_pos[i] = self._light_pos0[i] + dpos
            direction = self._light_dir0[i] + ddir
            self.model.light_dir[i] = direction / np.linalg.norm(direction)
        mujoco.mj_camlight(self.model, data)
        # One gain for the image: the lamps light the scene together (each lamp's share is not known
        # per pixel after MuJoCo has summed them).
        return float(np.mean(gains)) if gains else 1.0

    def close(self) -> None:
        """Release the GL context and the post-processing thread; put moved lamps back."""
        self.model.light_pos[:] = self._light_pos0
        self.model.light_dir[:] = self._light_dir0
        self._pool.shutdown()
        self._camera.close()
