"""Procedural object families: deterministic names, sizes, watertight meshes, analytic symmetries, the cache."""

import multiprocessing as mp

import numpy as np
import open3d as o3d
import pytest
import trimesh

from maris_vision.errors import MarisError
from maris_vision.objects.model import load_object, symmetry_transforms
from maris_vision.objects.procedural import registry
from maris_vision.objects.procedural.family import DIAMETER_RANGE_M
from maris_vision.objects.procedural.registry import FAMILIES, HELD_OUT_FAMILIES, build_shape, family_of, procedural_name

SEEDS = range(8)  # enough to meet every kind of every family (each draws one of 2-4 kinds)


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """Each test builds into its own cache, so a stale or shared cache cannot hide a change."""
    monkeypatch.setattr(registry, "PROCEDURAL_OBJECTS_DIR", tmp_path / "cache")
    return tmp_path / "cache"


def _distance_to_surface(vertices, faces):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)), o3d.core.Tensor(np.asarray(faces, np.uint32)))
    return lambda points: scene.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy()


def test_names_and_families():
    assert family_of("procedural:rock:20017") == "rock"
    assert family_of("pipe_orange") is None and family_of("parts/bracket.ply") is None
    assert set(HELD_OUT_FAMILIES) <= set(FAMILIES) and len(HELD_OUT_FAMILIES) >= 2
    assert len(set(FAMILIES) - set(HELD_OUT_FAMILIES)) >= 4  # training keeps most families
    for bad, message in [
        ("procedural:spoon:3", "unknown procedural family 'spoon'"),
        ("procedural:rock:-3", "non-negative integer"),
        ("procedural:rock", "expected procedural:<family>:<seed>"),
    ]:
        with pytest.raises(MarisError, match=message):
            load_object(bad)


@pytest.mark.parametrize("family", FAMILIES)
def test_same_name_same_bytes_other_seed_other_shape(family, cache, tmp_path, monkeypatch):
    name = procedural_name(family, 11)
    first = load_object(name)
    files = {p.name: p.read_bytes() for p in first.mesh_path.parent.iterdir()}
    monkeypatch.setattr(registry, "PROCEDURAL_OBJECTS_DIR", tmp_path / "again")  # built afresh, elsewhere
    again = load_object(name)
    assert again.mesh_path.parent != first.mesh_path.parent
    assert {p.name: p.read_bytes() for p in again.mesh_path.parent.iterdir()} == files
    other = load_object(procedural_name(family, 12))
    assert (other.mesh_path.parent / "mesh.obj").read_bytes() != files["mesh.obj"]
    assert first.name == name and family_of(first.name) == family


@pytest.mark.parametrize("family", FAMILIES)
def test_shapes_are_watertight_centred_and_sized_for_the_arm(family):
    kinds, colours = set(), set()
    for seed in SEEDS:
        m = load_object(procedural_name(family, seed))
        mesh = trimesh.Trimesh(m.vertices, m.faces)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, (family, seed)
        assert DIAMETER_RANGE_M[0] <= m.diameter_m <= DIAMETER_RANGE_M[1], (family, seed, m.diameter_m)
        assert np.abs(mesh.center_mass).max() < 1e-3 * m.diameter_m + 1e-5  # frame at the centre of mass
        assert np.all(np.linalg.eigvalsh(m.inertia) > 0) and 500 < m.mass_kg / mesh.volume < 8000
        assert m.collision or family == "rock"  # convex rocks collide through their own mesh
        # The resting rotation stands it on a hull face under its centre of mass: lowest point is a face.
        low = (m.vertices @ m.R_rest.T)[:, 2]
        assert np.sum(low < low.min() + 1e-4) >= 3
        kinds.add(yaml_kind := _procedural_info(m)["kind"])
        colours.add(tuple(np.round(m.rgba, 2)))
        assert yaml_kind
    assert len(kinds) >= 2, kinds  # the family draws its different kinds
    assert len(colours) == len(SEEDS)  # no two seeds share a colour exactly


def _procedural_info(model):
    import yaml

    return yaml.safe_load((model.mesh_path.parent / "object.yaml").read_text())["procedural"]


@pytest.mark.parametrize("family", FAMILIES)
def test_analytic_symmetries_map_the_surface_onto_itself(family):
    """Within BOP's tolerance (MSSD): no surface point moves more than 1 % of the diameter off the surface."""
    for seed in SEEDS:
        m = load_object(procedural_name(family, seed))
        distance = _distance_to_surface(m.vertices, m.faces)
        points, _ = trimesh.sample.sample_surface(trimesh.Trimesh(m.vertices, m.faces), 2000, seed=seed)
        transforms = symmetry_transforms(m, n_continuous=7)  # 7: steps no tessellation divides
        for T in transforms[1:]:
            moved = distance(points @ T[:3, :3].T + T[:3, 3])
            assert moved.max() <= 0.01 * m.diameter_m, (family, seed, moved.max() / m.diameter_m)
        # And the set is not too large: a half turn that is not a symmetry moves points far.
        for axis in np.eye(3):
            half = np.eye(4)
            half[:3, :3] = trimesh.transformations.rotation_matrix(np.pi, axis)[:3, :3]
            if not any(np.allclose(half, T, atol=1e-6) for T in transforms):
                assert distance(points @ half[:3, :3].T).max() > 0.01 * m.diameter_m or m.symmetries_continuous, (family, seed, axis)


def test_rocks_have_no_symmetry_and_lumpy_ones_are_not_convex():
    hull_fill = []
    for seed in range(16):
        m = load_object(procedural_name("rock", seed))
        assert not m.symmetries_continuous and not m.symmetries_discrete
        mesh = trimesh.Trimesh(m.vertices, m.faces)
        if _procedural_info(m)["kind"] == "lumps":
            hull_fill.append(mesh.volume / mesh.convex_hull.volume)
            assert {p.type for p in m.collision} == {"ellipsoid"} and len(m.collision) >= 2
    # Lumps that overlap much make a near-convex rock now and then; most have dents a hull would fill.
    assert len(hull_fill) >= 4 and np.median(hull_fill) < 0.95, hull_fill


def _load_in_process(args):
    cache_dir, name = args
    registry.PROCEDURAL_OBJECTS_DIR = cache_dir
    return load_object(name).mesh_path.read_bytes()


def test_two_processes_building_one_object_agree(cache):
    with mp.get_context("spawn").Pool(2) as pool:
        first, second = pool.map(_load_in_process, [(cache, "procedural:pipe_fitting:7")] * 2)
    assert first == second
    seeds = list((next(cache.iterdir())).iterdir())
    assert [p.name for p in seeds] == ["7"]  # no staging folder left behind


def test_build_is_quick_enough_for_a_dataset():
    import time

    start = time.process_time()
    for family in FAMILIES:
        build_shape(procedural_name(family, 99))
    assert time.process_time() - start < 10.0
