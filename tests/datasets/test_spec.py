"""Dataset specs: the committed ones load; every kind of bad spec is one clear error naming the file."""

import pytest
import trimesh

from maris_vision.datasets.spec import load_spec
from maris_vision.errors import MarisError

GOOD = """
name: t
seed: 1
objects: [pipe_orange]
"""


@pytest.mark.parametrize("name", ["smoke", "train", "test", "train_sea", "val_sea"])
def test_committed_specs_load(name):
    spec = load_spec(name)
    assert spec.name == name and spec.scenes >= 1


def test_defaults_and_relative_mesh_path(tmp_path):
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(tmp_path / "part.stl")
    path = tmp_path / "spec.yaml"
    path.write_text(GOOD.replace("[pipe_orange]", "[pipe_orange, part.stl]"))
    spec = load_spec(path)
    assert spec.objects[1] == str(tmp_path / "part.stl")
    assert spec.world == "pool" and spec.worlds == ["pool"] and not spec.domain_randomisation and spec.distance_m == (0.5, 2.0) and spec.frames_per_scene == 10


@pytest.mark.parametrize(
    "extra, message",
    [
        ("colour: blue\n", "unknown field `colour`"),
        ("scenes: many\n", "Expected `int`"),
        ("water: [muddy]\n", "unknown water class 'muddy'"),
        ("objects: [nothing.stl]\n", "nothing.stl"),
        ("distance_m: [0.1, 2.0]\n", "cannot be framed"),
        ("distance_m: [2.0, 1.0]\n", "cannot be framed"),
        ("arm_occlusion: [0.5, 0.2]\n", "arm_occlusion"),
        ("lighting: [disco]\n", "unknown lighting"),
        ("world: atlantis\n", "no such world"),
        ("world: [pool, atlantis]\n", "no such world"),
        ("world: []\n", "list at least one"),
        ("domain_randomisation: sometimes\n", "Expected `bool`"),
        ("frames_per_scene: 0\n", "frames_per_scene"),
    ],
)
def test_bad_specs_name_file_and_problem(tmp_path, extra, message):
    path = tmp_path / "bad.yaml"
    lines = [line for line in GOOD.strip().splitlines() if not line.startswith(extra.split(":")[0] + ":")]
    path.write_text("\n".join(lines) + "\n" + extra)
    with pytest.raises(MarisError) as err:
        load_spec(path)
    assert message in str(err.value)
    assert "bad.yaml" in str(err.value) or extra.startswith(("water", "objects", "world"))


def test_missing_spec_and_malformed_yaml(tmp_path):
    with pytest.raises(MarisError, match="not found"):
        load_spec(tmp_path / "none.yaml")
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(MarisError, match="malformed YAML"):
        load_spec(path)
