"""Procedural objects in dataset specs: the draw's expansion, disjoint seeds per split, the held-out
rule, and a real render of procedural shapes resting on the floor."""

import json

import mujoco
import numpy as np
import pytest

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.generator import generate
from maris_vision.datasets.spec import SEED_BLOCK, SPLIT_SEED_BLOCKS, load_spec
from maris_vision.errors import MarisError
from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import HELD_OUT_FAMILIES, family_of, parse_name
from maris_vision.render.geom_groups import FLOOR_GROUP
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.world import build_world, make_data

TRAINED = ["lathe", "extrusion", "pipe_fitting", "handled_box"]


def _spec(tmp_path, text, name="spec.yaml"):
    path = tmp_path / name
    path.write_text("name: p\nseed: 5\nwater: [clear]\n" + text)
    return path


def test_draw_expands_to_interleaved_names_reproducibly(tmp_path):
    path = _spec(tmp_path, f"split: val\nobjects: [pipe_orange]\nprocedural: {{families: {TRAINED}, per_family: 3}}\n")
    spec = load_spec(path)
    assert spec.objects[0] == "pipe_orange" and len(spec.objects) == 1 + 3 * len(TRAINED)
    assert [family_of(n) for n in spec.objects[1:5]] == TRAINED  # scenes cycle through the families
    assert load_spec(path).objects == spec.objects
    assert len(set(spec.objects)) == len(spec.objects)
    path.write_text(path.read_text().replace("seed: 5", "seed: 6"))
    assert not set(load_spec(path).objects[1:]) & set(spec.objects[1:])


def test_splits_draw_disjoint_seeds(tmp_path):
    seeds = {}
    for split in SPLIT_SEED_BLOCKS:
        families = TRAINED if split == "train" else TRAINED + list(HELD_OUT_FAMILIES)
        spec = load_spec(_spec(tmp_path, f"split: {split}\nprocedural: {{families: {families}, per_family: 5}}\n", f"{split}.yaml"))
        seeds[split] = {parse_name(n)[1] for n in spec.objects}
        start = SPLIT_SEED_BLOCKS[split] * SEED_BLOCK
        assert all(start <= s < start + SEED_BLOCK for s in seeds[split])
    assert not (seeds["train"] & seeds["val"]) and not (seeds["train"] & seeds["test"]) and not (seeds["val"] & seeds["test"])


@pytest.mark.parametrize(
    "text, message",
    [
        ("split: train\nprocedural: {families: [lathe, rock]}\n", "family 'rock' is held out of training"),
        ("split: train\nobjects: [procedural:wheel:12]\n", "family 'wheel' is held out of training"),
        ("split: train\nobjects: [procedural:lathe:2000001]\n", "a train spec takes procedural seeds in [0, 1000000)"),
        ("split: test\nprocedural: {families: [spoon]}\n", "unknown ['spoon']"),
        ("split: test\nprocedural: {families: [lathe], per_family: 0}\n", "per_family must be at least 1"),
        ("split: smoke\nprocedural: {families: [lathe]}\n", "split 'smoke' has no procedural seed block"),
        ("split: test\n", "objects must list at least one entry (or give procedural)"),
        ("split: test\nprocedural: {families: [lathe], count: 3}\n", "unknown field `count`"),
    ],
)
def test_bad_procedural_specs_name_the_file(tmp_path, text, message):
    with pytest.raises(MarisError) as err:
        load_spec(_spec(tmp_path, text, "bad.yaml"))
    assert message in str(err.value) and "bad.yaml" in str(err.value)


def _floor_gap(model, data, point):
    groups = np.zeros(6, np.uint8)
    groups[FLOOR_GROUP] = 1
    start = np.asarray(point, float) + [0, 0, 0.05]
    dist = mujoco.mj_ray(model, data, start, np.array([0.0, 0, -1]), groups, 1, -1, np.zeros(1, np.int32))
    return dist - 0.05


@pytest.mark.parametrize(
    "name, world_name",
    [("procedural:rock:4", "seabed"), ("procedural:pipe_fitting:11", "seabed"), ("procedural:pipe_fitting:1", "pool"), ("procedural:handled_box:1", "pool")],
)
def test_placed_on_the_floor_and_at_rest_under_gravity(name, world_name):
    """Lowered onto the floor (no floating, no sinking), and at rest: half a second of physics barely moves it."""
    world = build_world(world_name, [ObjectPlacement(name, ahead=(1.6, 0.0, 0.4))], seed=2)
    data = make_data(world)
    inst = world.objects[0]
    body = data.body(inst.body_name)
    v = inst.model.vertices @ body.xmat.reshape(3, 3).T + body.xpos
    gaps = [_floor_gap(world.model, data, p) for p in v[np.argsort(v[:, 2])[:200]]]
    assert -1e-3 < min(gaps) < 0.01, f"{name}: {min(gaps):.4f} m above the floor"
    start_pos, start_R = body.xpos.copy(), body.xmat.reshape(3, 3).copy()
    m = world.model
    vehicle = m.jnt_qposadr[m.joint("vehicle_root").id]
    hover = data.qpos[vehicle : vehicle + 7].copy()
    for _ in range(int(0.5 / m.opt.timestep)):
        data.qpos[vehicle : vehicle + 7] = hover  # the vehicle hovers; only the object is free
        data.qvel[: 6] = 0.0
        mujoco.mj_step(m, data)
    moved = np.linalg.norm(body.xpos - start_pos)
    tilt = np.degrees(np.arccos(np.clip((np.trace(start_R.T @ body.xmat.reshape(3, 3)) - 1) / 2, -1, 1)))
    assert moved < 0.02 and tilt < 8.0, f"{name}: moved {moved * 1000:.1f} mm, turned {tilt:.1f} deg"


def test_a_tiny_procedural_dataset_renders(tmp_path):
    spec = _spec(tmp_path, "split: test\nprocedural: {families: [rock, pipe_fitting], per_family: 1}\nscenes: 2\nframes_per_scene: 2\ndistance_m: [0.8, 1.2]\n")
    out = tmp_path / "out"
    assert generate(spec, out) == 2
    dataset = BopStereoDataset(out, "test")
    info = json.loads((out / "models" / "models_info.json").read_text())
    names = load_spec(spec).objects
    for obj_id, name in enumerate(names, start=1):
        model = load_object(name)
        entry = info[str(obj_id)]
        assert entry["diameter"] == pytest.approx(1000 * model.diameter_m, rel=1e-6)
        assert len(entry.get("symmetries_discrete", [])) == len(model.symmetries_discrete)
    for scene in (0, 1):
        sample = next(dataset.frames(scene))
        gt = sample.gt["left"][0]
        assert gt.obj_id == 1 + scene and gt.visib_fract > 0.5
        assert sample.rgb["left"].std() > 5  # a real image, not a blank
