"""Water forces MuJoCo's fluid model lacks: buoyancy with its righting moment, and currents.

MuJoCo's fluid model (the world's `density`/`viscosity`) gives drag against the medium's velocity
`opt.wind`, so a current is the medium moving: `opt.wind` set every physics step to a seeded
current, a steady part plus slow gusts. Buoyancy is a force up at the vehicle's centre of
buoyancy (render/uvms.xml numerics `buoyancy/*`), above its centre of mass, so a tilted vehicle
rights itself; it goes through `xfrc_applied` (world frame, about the body's centre of mass).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.robot import read_custom_numerics

WATER_DENSITY = 1000.0
GRAVITY = 9.81


@dataclass(frozen=True)
class Current:
    """A horizontal current: steady velocity plus gusts (sinusoids of seeded phase), world frame."""

    steady_m_s: NDArray[np.float64]  # (3,)
    gust_m_s: float = 0.0
    gust_period_s: float = 20.0
    phase: float = 0.0

    @classmethod
    def sample(cls, rng: np.random.Generator, max_speed_m_s: float) -> Current:
        """A current of seeded direction and speed up to `max_speed_m_s` (gusts are a fifth of it)."""
        speed = rng.uniform(0.0, max_speed_m_s)
        heading = rng.uniform(-np.pi, np.pi)
        steady = 0.8 * speed * np.array([np.cos(heading), np.sin(heading), 0.0])
        return cls(steady, gust_m_s=0.2 * speed, gust_period_s=rng.uniform(10.0, 30.0), phase=rng.uniform(0, 2 * np.pi))

    def velocity(self, t: float) -> NDArray[np.float64]:
        """The water's velocity at time t."""
        if self.gust_m_s == 0.0:
            return self.steady_m_s
        direction = self.steady_m_s / max(np.linalg.norm(self.steady_m_s), 1e-9)
        return self.steady_m_s + self.gust_m_s * np.sin(2 * np.pi * t / self.gust_period_s + self.phase) * direction


class WaterForces:
    """Applies buoyancy to the vehicle and the current to the medium, each physics step."""

    def __init__(self, model: mujoco.MjModel, robot_xml, current: Current | None = None, vehicle_body: str = "vehicle"):
        """Read the vehicle's displaced volume and centre of buoyancy from the robot file's numerics."""
        numerics = read_custom_numerics(robot_xml)
        self.volume_m3 = float(numerics["buoyancy/volume_m3"][0])
        self.center_vehicle = np.asarray(numerics["buoyancy/center"], float)
        self.body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, vehicle_body)
        self.current = current
        self.force_n = WATER_DENSITY * GRAVITY * self.volume_m3

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Set this step's buoyancy wrench and the medium's velocity (call before mj_step)."""
        R = data.xmat[self.body].reshape(3, 3)
        center = data.xpos[self.body] + R @ self.center_vehicle
        force = np.array([0.0, 0.0, self.force_n])
        data.xfrc_applied[self.body, :3] = force
        data.xfrc_applied[self.body, 3:] = np.cross(center - data.xipos[self.body], force)
        model.opt.wind[:] = 0.0 if self.current is None else self.current.velocity(data.time)

    def net_weight_n(self, model: mujoco.MjModel) -> float:
        """Weight minus buoyancy of the whole robot subtree (negative: it floats up)."""
        mass = float(model.body_subtreemass[self.body])
        return mass * GRAVITY - self.force_n
