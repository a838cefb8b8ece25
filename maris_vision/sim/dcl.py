"""The dynamic control layer: velocity controllers that make the simulated UVMS follow the TPC's ẏ.

The kinematic layer (TPC) outputs ẏ (control/system.py: arm joint rates; vehicle linear and angular
velocity, body frame) at 20-50 Hz; this layer runs at >= 200 Hz and turns it into actuator commands:
- vehicle: PI on body-frame velocity, scaled by the rigid-body mass and inertia, plus the net
  weight (gravity minus buoyancy) as feed-forward, allocated to the eight thrusters;
- arm: per joint PI on velocity plus MuJoCo's bias forces (gravity, Coriolis) as feed-forward,
  clipped to the motors' torque ranges;
- gripper: the finger servos' position targets (open or closed on the planned grasp).
Integrators are clamped so a saturated actuator does not wind up.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.control.system import ARM, VEHICLE, Y_DIM
from maris_vision.robot import ARM_JOINTS
from maris_vision.sim.thrusters import ThrusterAllocation
from maris_vision.sim.water_forces import WaterForces


@dataclass(frozen=True)
class DclGains:
    """Bandwidths (1/s) and integral rates of the velocity loops."""

    vehicle_linear: float = 3.0
    vehicle_angular: float = 4.0
    vehicle_integral: float = 1.0
    arm: float = 25.0  # 1/s, scaled per joint by its inertia (the wrist's is ~50x smaller than the shoulder's)
    arm_integral: float = 5.0  # 1/s, relative to the proportional gain
    integral_limit: float = 0.5  # share of the actuator range an integrator may hold


class VehicleVelocityController:
    """Body-frame velocity PI for the vehicle, through the thruster allocation."""

    def __init__(self, model: mujoco.MjModel, water: WaterForces, gains: DclGains = DclGains(), vehicle_body: str = "vehicle"):
        """Mass properties of the whole robot (the arm moves with the vehicle) and the thrusters."""
        self.body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, vehicle_body)
        joint = model.body_jntadr[self.body]
        self.qpos, self.qvel = model.jnt_qposadr[joint], model.jnt_dofadr[joint]
        self.mass = float(model.body_subtreemass[self.body])
        self.inertia = np.asarray(model.body_inertia[self.body], float)
        self.allocation = ThrusterAllocation.from_model(model, vehicle_body)
        self.water, self.gains = water, gains
        self.integral = np.zeros(6)
        self._wrench_limit = np.abs(self.allocation.B) @ self.allocation.max_thrust_n
        # Per axis: mass (or inertia) times the loop's bandwidth, so each axis responds at its bandwidth.
        self._scale = np.concatenate([self.mass * np.ones(3), self.inertia])
        self._bandwidth = np.array([gains.vehicle_linear] * 3 + [gains.vehicle_angular] * 3)

    def velocity(self, data: mujoco.MjData) -> NDArray[np.float64]:
        """[v; ω] in the body frame (MuJoCo's free joint: world linear, body angular)."""
        R = data.xmat[self.body].reshape(3, 3)
        qvel = data.qvel[self.qvel : self.qvel + 6]
        return np.concatenate([R.T @ qvel[:3], qvel[3:]])

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, reference: NDArray[np.float64], dt: float) -> None:
        """Thrusts that drive the body velocity toward `reference` = [v; ω] (body frame)."""
        g = self.gains
        error = np.asarray(reference, float) - self.velocity(data)
        scale, bandwidth = self._scale, self._bandwidth
        limit = g.integral_limit * self._wrench_limit
        self.integral = np.clip(self.integral + dt * g.vehicle_integral * bandwidth * scale * error, -limit, limit)
        R = data.xmat[self.body].reshape(3, 3)
        net_weight_world = np.array([0.0, 0.0, self.water.net_weight_n(model)])
        wrench = scale * bandwidth * error + self.integral
        wrench[:3] += R.T @ net_weight_world  # push against the net weight: up when heavy, down when buoyant
        self.allocation.set_controls(data, self.allocation.allocate(wrench))

    def reset(self) -> None:
        """Forget the integrators."""
        self.integral[:] = 0.0


class ArmVelocityController:
    """Per-joint velocity PI for the seven arm joints, with bias-force feed-forward."""

    def __init__(self, model: mujoco.MjModel, gains: DclGains = DclGains()):
        """Joint addresses and motor ranges of the arm."""
        self.dofs = np.array([model.jnt_dofadr[model.joint(j).id] for j in ARM_JOINTS])
        self.model = model
        self._mass = np.zeros((model.nv, model.nv))
        self.actuators = np.array([model.actuator(f"{j}_motor").id for j in ARM_JOINTS])
        self.torque_limit = np.abs(model.actuator_ctrlrange[self.actuators]).min(axis=1)
        self.gains = gains
        self.integral = np.zeros(len(ARM_JOINTS))

    def update(self, data: mujoco.MjData, reference: NDArray[np.float64], dt: float) -> None:
        """Motor torques that drive the arm's joint velocities toward `reference` (rad/s)."""
        g = self.gains
        error = np.asarray(reference, float) - data.qvel[self.dofs]
        # Gains per joint from its inertia in this posture: one bandwidth for every joint, stable at the DCL's rate.
        mujoco.mj_fullM(self.model, data, self._mass)
        k = g.arm * self._mass[self.dofs, self.dofs]
        limit = g.integral_limit * self.torque_limit
        self.integral = np.clip(self.integral + dt * g.arm_integral * k * error, -limit, limit)
        torque = data.qfrc_bias[self.dofs] + k * error + self.integral
        data.ctrl[self.actuators] = np.clip(torque, -self.torque_limit, self.torque_limit)

    def reset(self) -> None:
        """Forget the integrators."""
        self.integral[:] = 0.0


class GripperServos:
    """Position targets of the six finger servos."""

    def __init__(self, model: mujoco.MjModel):
        """The finger servo actuators by joint name."""
        self.model = model
        self.ids = {model.actuator(a).name.removesuffix("_servo"): a for a in range(model.nu) if model.actuator(a).name.endswith("_servo")}

    def command(self, data: mujoco.MjData, targets: dict[str, float]) -> None:
        """Set servo targets (rad, by finger joint name)."""
        for joint, angle in targets.items():
            data.ctrl[self.ids[joint]] = angle


class DynamicControlLayer:
    """Vehicle and arm velocity loops and the gripper, updated at the DCL rate."""

    def __init__(self, model: mujoco.MjModel, water: WaterForces, gains: DclGains = DclGains()):
        """Build the vehicle, arm and gripper controllers for a compiled world."""
        self.vehicle = VehicleVelocityController(model, water, gains)
        self.arm = ArmVelocityController(model, gains)
        self.gripper = GripperServos(model)

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, ydot: NDArray[np.float64], dt: float) -> None:
        """Follow ẏ: the arm's part by the arm's loops, the vehicle's twist by the thrusters."""
        ydot = np.asarray(ydot, float)
        if ydot.shape != (Y_DIM,) or not np.all(np.isfinite(ydot)):
            raise ValueError(f"ẏ must be {Y_DIM} finite values, got {ydot}")
        self.arm.update(data, ydot[ARM], dt)
        self.vehicle.update(model, data, ydot[VEHICLE], dt)

