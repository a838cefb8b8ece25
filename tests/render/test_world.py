"""World assembly: worlds compile with the robot and objects, seeded and deterministic."""

import functools
import itertools
import warnings

import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from maris_vision.errors import MarisError
from maris_vision.geometry import invert_T, make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.paths import UVMS_XML
from maris_vision.render.geom_groups import FLOOR_GROUP
from maris_vision.render.placement import PLACE_X_M, PLACE_Y_M, ObjectPlacement, PlacementError
from maris_vision.render.scene import DEFAULT_TARGET_XY_YAW, build_default_world
from maris_vision.render.scenery import KEEP_OUT_X_M, KEEP_OUT_Y_M
from maris_vision.render.world import build_world, list_worlds, make_data

WORLDS = ["pool", "seabed", "harbour"]
TWO = ("pipe_orange", "can")
SEEDS = range(25)  # enough to meet walls, piles and crowded clutter; each world builds in ~0.1 s


@pytest.fixture(scope="module", params=WORLDS)
def built(request):
    world = build_world(request.param, TWO, seed=3)
    return world, make_data(world)


def _names(model, objtype, count):
    return {mujoco.mj_id2name(model, objtype, i) for i in range(count)} - {None, ""}


def _object_vertices_world(data, inst):
    R = data.body(inst.body_name).xmat.reshape(3, 3)
    return inst.model.vertices @ R.T + data.body(inst.body_name).xpos


@functools.cache
def _seeded(name):
    """The world built with TWO for every seed in SEEDS, with its data (shared by the tests below)."""
    worlds = [build_world(name, TWO, seed=s) for s in SEEDS]
    return [(w, make_data(w)) for w in worlds]


def _floor_height(model, data, xy):
    """Height of the floor and walls (group 0) at (x, y), by a ray from above everything."""
    groups = np.zeros(6, np.uint8)
    groups[FLOOR_GROUP] = 1
    geom = np.zeros(1, np.int32)
    top = 100.0
    dist = mujoco.mj_ray(model, data, np.array([*xy[:2], top]), np.array([0.0, 0, -1]), groups, 1, -1, geom)
    assert dist >= 0 and model.geom_bodyid[geom[0]] == 0, "ray must hit the static floor"
    return top - dist


def _floor_gap(model, data, point):
    """Height of a point above the floor (rays hit group-0 geoms only), from 5 cm above it."""
    groups = np.zeros(6, np.uint8)
    groups[FLOOR_GROUP] = 1
    geom = np.zeros(1, np.int32)
    start = np.asarray(point, float) + [0, 0, 0.05]
    dist = mujoco.mj_ray(model, data, start, np.array([0.0, 0, -1]), groups, 1, -1, geom)
    assert dist >= 0 and model.geom_bodyid[geom[0]] == 0, "ray must hit the static floor"
    return dist - 0.05


def test_worlds_are_listed():
    assert set(WORLDS) <= set(list_worlds())


def test_world_compiles_with_robot_and_objects(built):
    world, _ = built
    m = world.model
    assert [o.body_name for o in world.objects] == ["obj_1", "obj_2"]
    assert [o.k for o in world.objects] == [1, 2]
    assert m.body("obj_1").id > 0 and m.body("obj_2").id > 0
    assert m.opt.density == 1000 and m.opt.viscosity == pytest.approx(0.0009)
    assert m.vis.global_.offwidth >= 640 and m.vis.global_.offheight >= 480
    # Each object is a free body with the mass and inertia of its model.
    for inst in world.objects:
        body = m.body(inst.body_name)
        assert m.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
        assert body.mass[0] == pytest.approx(inst.model.mass_kg)
        assert np.sort(body.inertia) == pytest.approx(np.sort(np.linalg.eigvalsh(inst.model.inertia)))


def test_robot_names_are_unchanged(built):
    world, _ = built
    robot = mujoco.MjModel.from_xml_path(str(UVMS_XML))
    m = world.model
    for objtype, n_robot, n_world in [
        (mujoco.mjtObj.mjOBJ_BODY, robot.nbody, m.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, robot.njnt, m.njnt),
        (mujoco.mjtObj.mjOBJ_CAMERA, robot.ncam, m.ncam),
        (mujoco.mjtObj.mjOBJ_LIGHT, robot.nlight, m.nlight),
        (mujoco.mjtObj.mjOBJ_SITE, robot.nsite, m.nsite),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, robot.nu, m.nu),
    ]:
        assert _names(robot, objtype, n_robot) <= _names(m, objtype, n_world)
    assert {"vehicle", "arm_base"} <= _names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody)
    assert {"cam_left", "cam_right"} <= _names(m, mujoco.mjtObj.mjOBJ_CAMERA, m.ncam)


def test_vehicle_hovers_at_its_pose(built):
    world, data = built
    T = world.vehicle_pose
    assert np.allclose(data.body("vehicle").xpos, T[:3, 3])
    assert np.allclose(data.body("vehicle").xmat.reshape(3, 3), T[:3, :3])
    below_hull = T[:3, 3] - [0, 0, 0.7]  # rays from higher up would hit the vehicle or its stowed arm
    assert _floor_gap(world.model, data, below_hull) + 0.7 == pytest.approx(1.4, abs=1e-6)


def _assert_resting_clear(world, data):
    """Objects touch neither the clutter nor each other, and their lowest vertex is just above the floor."""
    m = world.model
    object_bodies = {m.body(inst.body_name).id for inst in world.objects}
    object_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in object_bodies}
    for c in data.contact[: data.ncon]:
        if c.geom1 in object_geoms or c.geom2 in object_geoms:
            assert c.dist > -2e-3, "an object starts deep in the floor or another object"
    for inst in world.objects:
        v = _object_vertices_world(data, inst)
        low = v[np.argsort(v[:, 2])[:200]]
        gaps = [_floor_gap(m, data, p) for p in low]
        assert min(gaps) > -1e-3 and min(gaps) < 0.01, inst.model.name


@pytest.mark.parametrize("name", WORLDS)
def test_objects_start_clear_of_floor_and_clutter(name):
    for world, data in _seeded(name):
        _assert_resting_clear(world, data)


def test_default_scene_target_rests_on_the_seabed():
    x, y, yaw = DEFAULT_TARGET_XY_YAW
    for seed in range(5):
        world = build_default_world("seabed", seed=seed)
        data = make_data(world)
        pipe = world.objects[0]
        local = invert_T(world.vehicle_pose) @ pipe.T_world_obj
        assert local[:2, 3] == pytest.approx([x, y]), seed
        assert np.allclose(local[:3, :3], rotation_about_axis([0, 0, 1], yaw) @ pipe.model.R_rest)
        v = _object_vertices_world(data, pipe)
        gaps = [_floor_gap(world.model, data, p) for p in v[np.argsort(v[:, 2])[:200]]]
        assert -1e-3 < min(gaps) < 0.01, f"seed {seed}: pipe {min(gaps):.3f} m above the seabed"


def test_ahead_placement_is_in_the_vehicle_heading_frame():
    T_wv = make_T(rotation_about_axis([0, 0, 1], np.pi / 2), [1.0, -0.5, 1.4])
    world = build_world("pool", [ObjectPlacement("pipe_orange", ahead=(1.6, -0.1, 0.3))], vehicle_pose=T_wv)
    pipe = world.objects[0]
    local = invert_T(T_wv) @ pipe.T_world_obj
    assert local[:2, 3] == pytest.approx([1.6, -0.1])
    assert np.allclose(local[:3, :3], rotation_about_axis([0, 0, 1], 0.3) @ pipe.model.R_rest)
    with pytest.raises(MarisError, match="ahead"):
        build_world("pool", [ObjectPlacement("box", T_world_obj=np.eye(4), ahead=(1.6, 0, 0))])


def test_an_ahead_placement_off_the_floor_says_why_in_plain_numbers():
    ahead = (np.float64(40.0), 0.0, np.float64(-2.3860613704956912))
    with pytest.raises(PlacementError, match=r"object 1 \(pipe_orange\) at ahead \(x, y, yaw\) = \(40.000, 0.000, -2.386\) m, m, rad: "
                       "no floor under all of it"):
        build_world("pool", [ObjectPlacement("pipe_orange", ahead=ahead)])


def _clutter_ids(model):
    return [g for g in range(model.ngeom) if model.geom(g).name.startswith("clutter_")]


def _geom_points(model, data, g):
    """World points whose convex hull holds geom g: a mesh's vertices, else its bounding box's corners."""
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        first = model.mesh_vertadr[mesh]
        local = model.mesh_vert[first : first + model.mesh_vertnum[mesh]]
    else:
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        local = center + half * np.array(list(itertools.product((-1, 1), repeat=3)))
    return local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]


def _overlaps_keep_out(world, points):
    """Whether the footprint of world points overlaps the keep-out box (separating axis test)."""
    T = world.vehicle_pose
    xy = ((points - T[:3, 3]) @ T[:3, :3])[:, :2]  # the heading frame: the vehicle is level
    hull = xy[ConvexHull(xy).vertices]
    (x0, x1), (y0, y1) = KEEP_OUT_X_M, KEEP_OUT_Y_M
    box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    edges = np.concatenate([np.roll(hull, -1, axis=0) - hull, np.roll(box, -1, axis=0) - box])
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    a, b = hull @ normals.T, box @ normals.T
    return not np.any((a.max(axis=0) < b.min(axis=0)) | (b.max(axis=0) < a.min(axis=0)))


@pytest.mark.parametrize("name", ["seabed", "harbour"])
def test_clutter_stays_on_its_floor_and_out_of_the_keep_out_box(name):
    for world, data in _seeded(name):
        m = world.model
        start = {}  # floor height at the first geom of each piece, chain or rope
        for g in _clutter_ids(m):
            piece = "_".join(m.geom(g).name.split("_")[:3])  # clutter_<kind>_<i>
            z0 = start.setdefault(piece, _floor_height(m, data, data.geom_xpos[g]))
            assert data.geom_xpos[g][2] - z0 < 0.5, f"seed {world.seed}: {m.geom(g).name} climbs a wall"
            inside = _overlaps_keep_out(world, _geom_points(m, data, g))
            assert not inside, f"seed {world.seed}: {m.geom(g).name} in the keep-out box"


def test_objects_are_in_front_of_the_vehicle(built):
    world, data = built
    for inst in world.objects:
        v_vehicle = (_object_vertices_world(data, inst) - world.vehicle_pose[:3, 3]) @ world.vehicle_pose[
            :3, :3
        ]
        ahead = (v_vehicle[:, 0] > 0.8) & (np.abs(v_vehicle[:, 1]) < 0.75)
        assert ahead.any(), inst.model.name


def test_placement_follows_a_given_vehicle_pose():
    T_wv = make_T(rotation_about_axis([0, 0, 1], np.pi / 2), [1.0, -0.5, 1.4])
    world = build_world("pool", ("box", "valve_wheel", "can"), seed=5, vehicle_pose=T_wv)
    data = make_data(world)
    assert np.allclose(world.vehicle_pose, T_wv)
    for inst in world.objects:
        local = invert_T(T_wv) @ inst.T_world_obj
        assert PLACE_X_M[0] <= local[0, 3] <= PLACE_X_M[1] and abs(local[1, 3]) <= PLACE_Y_M[1]
        assert np.allclose(data.body(inst.body_name).xpos, inst.T_world_obj[:3, 3])


def test_given_pose_and_model_are_used():
    T = make_T(rotation_about_axis([0, 0, 1], 0.3), [1.2, 0.1, 0.2])
    box = load_object("box")
    world = build_world("harbour", [ObjectPlacement(box, T), "pipe_grey"], seed=1)
    data = make_data(world)
    assert world.objects[0].model is box
    assert np.allclose(data.body("obj_1").xpos, T[:3, 3])
    assert np.allclose(data.body("obj_1").xmat.reshape(3, 3), T[:3, :3])
    assert world.objects[1].model.name == "pipe_grey"


def test_new_mesh_object_in_world(tmp_path):
    path = tmp_path / "blob.stl"
    trimesh.creation.icosphere(subdivisions=2, radius=0.08).export(path)
    world = build_world("pool", [path], seed=0)
    assert world.objects[0].model.source == "mesh"
    assert world.model.geom("obj_1_visual").contype == 1  # no primitives: the mesh collides


def _clutter(world):
    m = world.model
    return [(m.geom(g).name, *m.geom_pos[g]) for g in range(m.ngeom) if m.geom(g).name.startswith("clutter_")]


@pytest.mark.parametrize("seed", [-1, 2.0, "3", True])
def test_bad_seed_is_a_clear_error(seed):
    with pytest.raises(MarisError, match=f"seed must be a non-negative integer, got {seed!r}"):
        build_world("pool", seed=seed)


@pytest.mark.parametrize("name", ["seabed", "harbour"])
def test_same_seed_same_world_different_seed_different_clutter(name):
    a, b, c = (build_world(name, TWO, seed=s) for s in (7, 7, 8))
    assert a.spec.to_xml() == b.spec.to_xml()
    assert np.array_equal(a.model.hfield_data, b.model.hfield_data)
    assert len(_clutter(a)) > 10 and _clutter(a) == _clutter(b)
    assert _clutter(a) != _clutter(c)
    assert a.spec.to_xml() != c.spec.to_xml()


def test_assembled_spec_saves_and_recompiles_without_warnings(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default warning handler would write MUJOCO_LOG.TXT here
    world = build_world("pool", TWO, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xml = world.spec.to_xml()
        world.spec.compile()
    assert "obj_1" in xml and not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_missing_world_lists_available():
    with pytest.raises(MarisError, match="available worlds: .*pool") as err:
        build_world("atlantis")
    assert err.value.path.name == "atlantis.xml"


def test_broken_world_xml_names_the_file(tmp_path):
    unparsable = tmp_path / "unparsable.xml"
    unparsable.write_text("<mujoco><worldbody><geom type='plane' size='1 1 0.1'></worldbody>")
    with pytest.raises(MarisError) as err:
        build_world(unparsable)
    assert err.value.path == unparsable and "\n" not in str(err.value)
    bad_ref = tmp_path / "bad_ref.xml"
    bad_ref.write_text(
        "<mujoco><worldbody>"
        "<geom name='floor' type='plane' size='1 1 0.1' material='nope'/>"
        "</worldbody></mujoco>"
    )
    with pytest.raises(MarisError, match="compile") as err:
        build_world(bad_ref)
    assert err.value.path == bad_ref and "nope" in str(err.value) and "\n" not in str(err.value)


def test_world_generator_problems_name_the_file(tmp_path):
    unknown = tmp_path / "unknown_generator.xml"
    unknown.write_text(
        "<mujoco><custom><text name='world/generator' data='moon'/></custom>"
        "<worldbody><geom name='floor' type='plane' size='1 1 0.1'/></worldbody></mujoco>"
    )
    with pytest.raises(MarisError, match="unknown world/generator 'moon'") as err:
        build_world(unknown)
    assert err.value.path == unknown
    flat = tmp_path / "flat_seabed.xml"
    flat.write_text(
        "<mujoco><custom><text name='world/generator' data='seabed'/></custom>"
        "<worldbody><geom name='floor' type='plane' size='1 1 0.1'/></worldbody></mujoco>"
    )
    with pytest.raises(MarisError, match="height-field") as err:
        build_world(flat)
    assert err.value.path == flat
