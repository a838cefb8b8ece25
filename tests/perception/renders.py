"""Real renders for the perception tests, made the way the generator makes them: one stereo frame, or a dataset from a spec."""

import mujoco
import numpy as np
import yaml

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.generator import OPEN_FINGERS, generate, vehicle_pose_for_range
from maris_vision.geometry import invert_T, make_T, quat_wxyz_from_matrix
from maris_vision.perception.rectify import Rectifier
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import build_world, make_data, set_joint_angles
from maris_vision.rig import SIDES, rig_from_model
from maris_vision.robot import STOWED_POSTURE


def render_at_range(placement: ObjectPlacement, water: str, range_m: float, slide_m: float = 0.0):
    """One stereo frame of the pool (seed 3, the water drawn with seed 5): the vehicle placed `range_m` from the object
    and facing it, then moved `slide_m` along the object's z axis, the arm stowed. The rig, the object's true pose in
    the rectified left frame and the rectified pair."""
    world = build_world("pool", objects=[placement], seed=3)
    data = make_data(world)
    rig = rig_from_model(world.robot_xml)
    renderer = StereoRenderer(world, load_water_class(water).sample(np.random.default_rng(5)), seed=11)
    model = world.model
    mujoco.mj_forward(model, data)
    body = model.body(world.objects[0].body_name).id
    T_world_obj = make_T(data.xmat[body].reshape(3, 3), data.xpos[body])
    towards = T_world_obj[:3, 3] - world.vehicle_pose[:3, 3]
    T_world_vehicle = vehicle_pose_for_range(T_world_obj, rig.T_vehicle_cam_left, range_m, float(np.arctan2(towards[1], towards[0])))
    T_world_vehicle[:3, 3] += slide_m * T_world_obj[:3, 2]
    q = model.jnt_qposadr[model.joint("vehicle_root").id]
    data.qpos[q : q + 3] = T_world_vehicle[:3, 3]
    data.qpos[q + 3 : q + 7] = quat_wxyz_from_matrix(T_world_vehicle[:3, :3])
    set_joint_angles(model, data, dict(STOWED_POSTURE) | OPEN_FINGERS)
    frame = renderer.render(data)
    renderer.close()
    T_rect_obj = rig.T_rect_cam_left @ invert_T(frame.camera("left").T_world_cam) @ T_world_obj
    return rig, T_rect_obj, Rectifier(rig).pair({side: frame.camera(side).rgb for side in SIDES})


def generated_dataset(tmp_path_factory, spec_text: str) -> BopStereoDataset:
    """The dataset a spec (YAML text) generates, in a fresh temporary directory, read as its split."""
    spec = yaml.safe_load(spec_text)
    out = tmp_path_factory.mktemp(spec["name"])
    path = out / f"{spec['name']}.yaml"
    path.write_text(spec_text)
    generate(path, out / "dataset")
    return BopStereoDataset(out / "dataset", spec["split"])
