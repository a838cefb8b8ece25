"""Datasets with domain randomisation and world lists: deterministic, recorded, ground truth exact, old specs unchanged."""

import json

import yaml

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.check import check_dataset
from maris_vision.datasets.generator import generate, plan_scene
from maris_vision.datasets.spec import load_spec
from maris_vision.paths import DATASETS_DIR

# What a randomisation may change in a scene: the colour images and the record of the scene's conditions.
LOOK = ("rgb_left", "rgb_right", "scene_robot.json")


def _files(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _smoke_variant(tmp_path, name, **changes):
    doc = yaml.safe_load((DATASETS_DIR / "smoke.yaml").read_text()) | changes
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _robot(root, scene):
    return json.loads((root / "test" / f"{scene:06d}" / "scene_robot.json").read_text())


def test_randomised_scenes_keep_the_ground_truth_and_record_their_draws(smoke, tmp_path):
    spec = _smoke_variant(tmp_path, "smoke_dr", domain_randomisation=True)
    out = tmp_path / "dr"
    generate(spec, out)
    plain, randomised = _files(smoke), _files(out)
    assert plain.keys() == randomised.keys()
    truth = [p for p in plain if not any(part in LOOK for part in p.parts)]
    assert len(truth) > 30  # depth, masks, poses, cameras, models: every one identical
    assert all(plain[p] == randomised[p] for p in truth), [str(p) for p in truth if plain[p] != randomised[p]]
    images = [p for p in plain if any(part in LOOK[:2] for part in p.parts)]
    assert len(images) == 2 * 2 * 3
    assert all(plain[p] != randomised[p] for p in images)
    records = [_robot(out, s)["randomisation"] for s in (0, 1)]
    assert records[0] != records[1] and records[0]["exposure"] != records[1]["exposure"]
    conditions = BopStereoDataset(out, "test").conditions(0)
    assert conditions.randomisation == records[0] and conditions.world is None
    # The water record holds the veiling light the scene was rendered with: the class's sample, tinted.
    tint = records[0]["backscatter_tint"]
    plain_water, water = _robot(smoke, 0)["water"], _robot(out, 0)["water"]
    assert all(abs(b - a * t) < 1e-12 for a, b, t in zip(plain_water["B_inf"], water["B_inf"], tint))
    assert "randomisation" not in _robot(smoke, 0)
    # Same seed, same bytes, whatever the worker count.
    again = tmp_path / "dr_again"
    generate(spec, again, workers=2)
    assert _files(again) == randomised


def test_a_world_list_cycles_worlds_after_water_and_lighting(smoke, tmp_path):
    spec = _smoke_variant(tmp_path, "smoke_worlds", world=["pool", "harbour"], scenes=3)
    assert [plan_scene(load_spec(spec), s).world for s in range(3)] == ["pool", "pool", "harbour"]
    out = tmp_path / "worlds"
    generate(spec, out)
    # The pool scenes are the single-world spec's scenes, byte for byte, but for the world they record.
    plain, listed = _files(smoke), _files(out)
    for path, content in plain.items():
        if path.name == "scene_robot.json":
            recorded = json.loads(listed[path])
            assert recorded.pop("world") == "pool" and recorded == json.loads(content)
        else:
            assert listed[path] == content, path
    assert _robot(out, 2)["world"] == "harbour"
    assert BopStereoDataset(out, "test").conditions(2).world == "harbour"
    assert check_dataset(out).scenes == 3


def test_committed_sea_specs_cross_every_world_water_and_lighting():
    for name, split in (("train_sea", "train"), ("val_sea", "val")):
        spec = load_spec(name)
        assert spec.split == split and spec.domain_randomisation
        combos = {(p.world, p.water, p.lighting) for p in (plan_scene(spec, s) for s in range(spec.scenes))}
        assert len(combos) == 3 * 4 * 2
        assert not any(obj.startswith(("procedural:rock", "procedural:wheel")) for obj in spec.objects)
    train, val = load_spec("train_sea"), load_spec("val_sea")
    procedural = [{o for o in s.objects if o.startswith("procedural:")} for s in (train, val)]
    assert procedural[0] and procedural[1] and not procedural[0] & procedural[1]
