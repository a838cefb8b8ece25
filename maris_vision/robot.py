"""The UVMS kinematic model (Pinocchio) built from `render/uvms.xml`, and MuJoCo state conversion.

MuJoCo and Pinocchio share the joint order of the MJCF tree but differ at the free joint:
MuJoCo stores the vehicle quaternion as wxyz and its velocity as (world-frame linear,
body-frame angular); Pinocchio stores xyzw and (body-frame linear, body-frame angular).
The conversions below are the only place where this is handled.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from maris_vision.errors import MarisError, one_line
from maris_vision.geometry import make_T, matrix_from_quat_xyzw, optical_from_mjcam, quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from maris_vision.paths import UVMS_XML

ARM_JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6", "j7")
FINGER_JOINTS = tuple(f"finger_{f}_j{i}" for f in "abc" for i in (1, 2))
CAMERAS = ("cam_left", "cam_right")
# Arm folded under the hull, out of the cameras' view and clear of a floor 1.4 m below the vehicle.
STOWED_POSTURE = {"j1": 0.0, "j2": -1.4, "j3": 0.0, "j4": 2.2, "j5": 0.0, "j6": 1.5, "j7": 0.0}


def pin_q_from_mj_qpos(qpos: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pinocchio configuration from a robot-only MuJoCo qpos (free-joint quaternion wxyz -> xyzw)."""
    q = np.array(qpos, dtype=float)
    q[3:7] = quat_wxyz_to_xyzw(qpos[3:7])
    return q


def mj_qpos_from_pin_q(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Robot-only MuJoCo qpos from a Pinocchio configuration (free-joint quaternion xyzw -> wxyz)."""
    qpos = np.array(q, dtype=float)
    qpos[3:7] = quat_xyzw_to_wxyz(q[3:7])
    return qpos


def pin_v_from_mj_qvel(qpos: NDArray[np.float64], qvel: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pinocchio velocity from MuJoCo qvel: the free joint's linear part goes from world to body frame."""
    R_world_vehicle = matrix_from_quat_xyzw(quat_wxyz_to_xyzw(qpos[3:7]))
    v = np.array(qvel, dtype=float)
    v[0:3] = R_world_vehicle.T @ qvel[0:3]
    return v


def mj_qvel_from_pin_v(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """MuJoCo qvel from a Pinocchio velocity: the free joint's linear part goes from body to world frame."""
    R_world_vehicle = matrix_from_quat_xyzw(q[3:7])
    qvel = np.array(v, dtype=float)
    qvel[0:3] = R_world_vehicle @ v[0:3]
    return qvel


def read_custom_numerics(xml_path: Path) -> dict[str, NDArray[np.float64]]:
    """The `<custom><numeric>` entries of an MJCF file (joint velocity limits, buoyancy, gripper)."""
    root = ET.parse(xml_path).getroot()
    return {
        el.get("name"): np.array(el.get("data", "").split(), dtype=float)
        for el in root.iter("numeric")
        if el.get("name")
    }


@dataclass
class UVMSModel:
    """Pinocchio model of the vehicle-manipulator system, loaded from the same MJCF as MuJoCo."""

    xml_path: Path = UVMS_XML
    model: pin.Model = field(init=False)
    data: pin.Data = field(init=False)
    numerics: dict[str, NDArray[np.float64]] = field(init=False)

    def __post_init__(self) -> None:
        self.xml_path = Path(self.xml_path)
        if not self.xml_path.is_file():
            raise MarisError("robot model file not found", self.xml_path)
        try:
            self.model = pin.buildModelFromMJCF(str(self.xml_path))
            self.numerics = read_custom_numerics(self.xml_path)
        except (RuntimeError, ValueError, ET.ParseError) as exc:
            raise MarisError(f"Pinocchio cannot load the robot model: {one_line(exc)}", self.xml_path) from exc
        self.data = self.model.createData()

    @property
    def link_names(self) -> list[str]:
        """Names of every body of the robot (vehicle, arm links, fingers), in tree order."""
        return [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]

    def joint_q_index(self, joint_name: str) -> int:
        """Index in q of a one-DOF joint."""
        return self.model.joints[self.model.getJointId(joint_name)].idx_q

    def joint_state_problem(self, joint_names: tuple[str, ...], joint_angles: NDArray[np.float64], tolerance: float = 0.05) -> str | None:
        """Why these joint angles cannot be the robot's (unknown joint, non-finite or beyond a limit), or None."""
        angles = np.asarray(joint_angles, dtype=float).reshape(-1)
        if len(angles) != len(joint_names):
            return f"{len(joint_names)} joint names but {len(angles)} joint angles"
        if not np.all(np.isfinite(angles)):
            return f"non-finite joint angles for {[n for n, a in zip(joint_names, angles) if not np.isfinite(a)]}"
        for name, angle in zip(joint_names, angles):
            if not self.model.existJointName(name):
                return f"unknown joint {name!r}"
            i = self.joint_q_index(name)
            lo, hi = self.model.lowerPositionLimit[i], self.model.upperPositionLimit[i]
            if not lo - tolerance <= angle <= hi + tolerance:
                return f"joint {name} at {angle:.3f} rad is outside its limits [{lo:.3f}, {hi:.3f}]"
        return None

    def velocity_limits(self, joint_names: tuple[str, ...] = ARM_JOINTS + FINGER_JOINTS) -> NDArray[np.float64]:
        """Joint velocity limits (rad/s) read from the model's custom numerics."""
        finger = float(self.numerics["velocity_limit/finger"][0])
        return np.array([self.numerics.get(f"velocity_limit/{j}", [finger])[0] for j in joint_names])

    def q_from_state(self, T_world_vehicle: NDArray[np.float64], joint_angles: dict[str, float]) -> NDArray[np.float64]:
        """Configuration from a vehicle pose and named joint angles (joints not named stay at zero)."""
        q = pin.neutral(self.model)
        q[:7] = pin.SE3ToXYZQUAT(pin.SE3(T_world_vehicle[:3, :3], T_world_vehicle[:3, 3]))
        for name, angle in joint_angles.items():
            q[self.joint_q_index(name)] = angle
        return q

    def forward(self, q: NDArray[np.float64]) -> None:
        """Run forward kinematics and update every frame placement for configuration q."""
        pin.framesForwardKinematics(self.model, self.data, q)

    def T_world_frame(self, name: str) -> NDArray[np.float64]:
        """World pose of a frame (body, site or joint name) after `forward`."""
        if not self.model.existFrame(name):
            raise MarisError(f"robot model has no frame named {name!r}", self.xml_path)
        M = self.data.oMf[self.model.getFrameId(name)]
        return make_T(M.rotation, M.translation)

    def T_world_cam(self, side: str) -> NDArray[np.float64]:
        """World pose of a camera's OpenCV optical frame after `forward` (the site follows MuJoCo's -z camera)."""
        return optical_from_mjcam(self.T_world_frame(f"cam_{side}"))

    def reach(
        self, q: NDArray[np.float64], frame: str, target_world: NDArray[np.float64], iterations: int = 60, damping: float = 0.05
    ) -> tuple[NDArray[np.float64], float]:
        """Arm joints moved (vehicle fixed) so `frame` approaches a world point: damped least squares.

        Returns the configuration, within joint limits, and the remaining distance (m); a target
        out of reach ends as close as the arm gets.
        """
        q = np.array(q, dtype=float)
        frame_id = self.model.getFrameId(frame)
        arm_v = np.array([self.model.joints[self.model.getJointId(j)].idx_v for j in ARM_JOINTS])
        arm_q = np.array([self.joint_q_index(j) for j in ARM_JOINTS])
        lo, hi = self.model.lowerPositionLimit[arm_q], self.model.upperPositionLimit[arm_q]
        error = np.inf
        for _ in range(iterations):
            self.forward(q)
            e = np.asarray(target_world, dtype=float) - self.data.oMf[frame_id].translation
            error = float(np.linalg.norm(e))
            if error < 1e-4:
                break
            J = pin.computeFrameJacobian(self.model, self.data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, arm_v]
            step = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(3), e)
            q[arm_q] = np.clip(q[arm_q] + step, lo, hi)
        return q, error

    def random_configuration(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A random configuration within joint limits and a random vehicle pose (for tests and sampling)."""
        q = pin.neutral(self.model)
        lo, hi = self.model.lowerPositionLimit[7:], self.model.upperPositionLimit[7:]
        q[7:] = rng.uniform(lo, hi)
        quat = rng.normal(size=4)
        q[:3] = rng.uniform(-5, 5, size=3)
        q[3:7] = quat / np.linalg.norm(quat)
        return q
