"""Water forces and the dynamic control layer on the real MuJoCo world: buoyancy rights the vehicle, the velocity loops follow."""

import mujoco
import numpy as np
import pytest

from maris_vision.control.system import VEHICLE_LINEAR, Y_DIM
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.world import build_world, make_data
from maris_vision.sim.dcl import DynamicControlLayer
from maris_vision.sim.water_forces import Current, WaterForces


@pytest.fixture(scope="module")
def world():
    return build_world("pool", objects=[ObjectPlacement("pipe_orange", ahead=(1.8, 0.0, 0.5))], seed=0)


def _run(world, seconds, current=None, ydot_at=lambda t: np.zeros(Y_DIM), control=True, tilt=None):
    m, d = world.model, make_data(world)
    if tilt is not None:  # pitch the vehicle by `tilt` rad about its y axis
        a = m.jnt_qposadr[m.joint("vehicle_root").id] + 3
        q = d.qpos[a : a + 4].copy()
        mujoco.mju_mulQuat(d.qpos[a : a + 4], q, np.array([np.cos(tilt / 2), 0, np.sin(tilt / 2), 0]))
        mujoco.mj_forward(m, d)
    water = WaterForces(m, world.robot_xml, current)
    dcl = DynamicControlLayer(m, water)
    body = m.body("vehicle").id
    start = d.xpos[body].copy()
    for k in range(int(seconds / m.opt.timestep)):
        water.apply(m, d)
        if control and k % 2 == 0:
            dcl.update(m, d, ydot_at(d.time), 2 * m.opt.timestep)
        mujoco.mj_step(m, d)
    return d.xpos[body] - start, d.xmat[body].reshape(3, 3), dcl.vehicle.velocity(d)


def test_buoyancy_is_one_percent_positive_and_rights_the_vehicle(world):
    water = WaterForces(world.model, world.robot_xml)
    assert water.net_weight_n(world.model) < 0 and abs(water.net_weight_n(world.model)) < 0.02 * water.force_n
    _, R, _ = _run(world, 15.0, control=False, tilt=np.deg2rad(20))
    assert np.degrees(np.arccos(R[2, 2])) < 8.0  # from 20 deg back near level (drag while it floats up tilts it a little)


def test_station_keeping_against_a_current(world):
    drift, _, velocity = _run(world, 15.0, current=Current(np.array([0.3, 0.0, 0.0])))
    assert np.linalg.norm(drift) < 0.15 and np.linalg.norm(velocity[:3]) < 0.01


def test_vehicle_follows_a_velocity_step(world):
    ydot = np.zeros(Y_DIM)
    ydot[VEHICLE_LINEAR] = [0.2, 0.0, 0.0]  # surge
    drift, _, velocity = _run(world, 6.0, ydot_at=lambda t: ydot)
    assert abs(velocity[0] - 0.2) < 0.02 and drift[0] > 0.8


def test_dcl_refuses_non_finite_references(world):
    m, d = world.model, make_data(world)
    dcl = DynamicControlLayer(m, WaterForces(m, world.robot_xml))
    with pytest.raises(ValueError, match="finite"):
        dcl.update(m, d, np.full(Y_DIM, np.nan), 0.004)
