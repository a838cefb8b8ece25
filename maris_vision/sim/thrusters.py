"""Thruster allocation: the vehicle's thrusters (site actuators in render/uvms.xml) to a body wrench.

The allocation matrix B maps thrusts (N) to the wrench [force; torque] on the vehicle, in the vehicle
frame about its origin. A desired wrench is allocated by least squares (the pseudo-inverse of B);
where a thruster would saturate, all thrusts are scaled down together so the wrench keeps its
direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.geometry import matrix_from_quat_wxyz


@dataclass(frozen=True)
class ThrusterAllocation:
    """Allocation matrix and thrust limits of the vehicle's thrusters."""

    actuator_ids: NDArray[np.int_]
    B: NDArray[np.float64]  # (6, n): thrusts -> [force; torque] in the vehicle frame
    max_thrust_n: NDArray[np.float64]

    @classmethod
    def from_model(cls, model: mujoco.MjModel, vehicle_body: str = "vehicle") -> ThrusterAllocation:
        """Allocation of every site actuator mounted on the vehicle body."""
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, vehicle_body)
        ids, columns, limits = [], [], []
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_SITE:
                continue
            site = model.actuator_trnid[a, 0]
            if model.site_bodyid[site] != body:
                continue
            if not model.actuator_ctrllimited[a]:
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
                raise MarisError(f"thruster actuator {name!r} has no ctrlrange: its thrust limit is unknown")
            R_body_site = matrix_from_quat_wxyz(model.site_quat[site])
            gear = model.actuator_gear[a]
            force = R_body_site @ gear[:3]
            torque = np.cross(model.site_pos[site], force) + R_body_site @ gear[3:]
            ids.append(a)
            columns.append(np.concatenate([force, torque]))
            limits.append(np.abs(model.actuator_ctrlrange[a]).min())
        if len(ids) < 6:
            raise MarisError(f"vehicle has {len(ids)} thrusters; six are needed to control a body wrench")
        B = np.array(columns).T
        if np.linalg.matrix_rank(B) < 6:
            raise MarisError("thruster layout cannot produce every body wrench (allocation matrix rank < 6)")
        return cls(actuator_ids=np.array(ids), B=B, max_thrust_n=np.array(limits))

    def allocate(self, wrench_vehicle: NDArray[np.float64]) -> NDArray[np.float64]:
        """Thrusts (N) producing `wrench_vehicle` = [force; torque], scaled down together if one saturates."""
        wrench = np.asarray(wrench_vehicle, dtype=float).reshape(6)
        if not np.all(np.isfinite(wrench)):
            raise ValueError(f"wrench must be finite, got {wrench}")
        thrusts = np.linalg.pinv(self.B) @ wrench
        overload = np.max(np.abs(thrusts) / self.max_thrust_n)
        return thrusts / overload if overload > 1.0 else thrusts

    def wrench(self, thrusts: NDArray[np.float64]) -> NDArray[np.float64]:
        """Body wrench [force; torque] (vehicle frame, about its origin) of the given thrusts."""
        return self.B @ np.asarray(thrusts, dtype=float)

    def set_controls(self, data: mujoco.MjData, thrusts: NDArray[np.float64]) -> None:
        """Write thrusts into the thruster actuators' controls."""
        data.ctrl[self.actuator_ids] = thrusts
