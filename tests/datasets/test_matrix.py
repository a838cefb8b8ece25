"""Evaluation matrices: expansion into cells, seeds, sizes of the committed matrices, bad input, and a tiny real run."""

import csv
import json

import numpy as np
import pytest
import yaml

from maris_vision.datasets.generator import plan_scene
from maris_vision.datasets.matrix import cell_seed, expand, generate_matrix, load_matrix
from maris_vision.errors import MarisError
from maris_vision.objects.procedural.registry import HELD_OUT_FAMILIES, family_of
from maris_vision.paths import DATASETS_DIR

COMMITTED = ("matrix_val", "matrix_test")


@pytest.fixture(scope="module")
def committed():
    """The committed matrices, each loaded (and every cell's spec validated) once."""
    return {name: load_matrix(name) for name in COMMITTED}


def test_a_matrix_expands_to_one_spec_per_world_water_and_group(committed):
    matrix, cells = committed["matrix_val"]
    assert matrix.split == "val" and committed["matrix_test"][0].split == "test"
    assert len(cells) == len(matrix.worlds) * len(matrix.waters) * len(matrix.groups)
    assert {(c.world, c.water, c.group) for c in cells} == {(w, q, g) for w in matrix.worlds for q in matrix.waters for g in matrix.groups}
    assert set(matrix.worlds) == {"pool", "seabed", "harbour"} and set(matrix.waters) == {"clear", "coastal", "turbid", "extreme"}
    for c in cells:
        assert c.spec.world == c.world and c.spec.water == [c.water] and c.spec.split == "val"
        group = matrix.groups[c.group]
        if "objects" in group:
            assert c.spec.objects == group["objects"], "a group's fields pass through to its cells"
        else:  # a procedural draw: its families' shapes, from the val block
            assert c.spec.procedural.families == group["procedural"]["families"]
            assert {family_of(o) for o in c.spec.objects} == set(group["procedural"]["families"])
        assert c.spec.seed == cell_seed(matrix.seed, c.world, c.water, c.group)
        assert c.spec.arm_occlusion[1] > 0, "the arm in view"
    assert {family_of(o) for c in cells if c.group == "unseen" for o in c.spec.objects} == set(HELD_OUT_FAMILIES)
    extreme = next(c for c in cells if c.water == "extreme")
    assert extreme.spec.distance_m == tuple(matrix.by_water["extreme"]["distance_m"])


def test_seeds_are_distinct_and_disjoint_between_val_test_and_every_other_spec(committed):
    val = {c.spec.seed for c in committed["matrix_val"][1]}
    test = {c.spec.seed for c in committed["matrix_test"][1]}
    assert len(val) == len(committed["matrix_val"][1]) and len(test) == len(committed["matrix_test"][1])
    assert not val & test
    others = {yaml.safe_load(p.read_text())["seed"] for p in DATASETS_DIR.glob("*.yaml") if not p.stem.startswith("matrix_")}
    assert not (val | test) & others


@pytest.mark.parametrize("name", COMMITTED)
def test_every_committed_cell_is_large_enough_to_tell(committed, name):
    """At least 600 frames from 10 scenes in every cell; in extreme water, 600 frames within 0.8 m (what its figures count)."""
    for cell in committed[name][1]:
        distances = [plan_scene(cell.spec, s).distances_m for s in range(cell.spec.scenes)]
        reach = 0.8 if cell.water == "extreme" else np.inf
        counted = [int((d <= reach).sum()) for d in distances]
        assert sum(counted) >= 600 and sum(n > 0 for n in counted) >= 10, (cell.key, sum(counted))
        assert cell.spec.distance_m[1] - cell.spec.distance_m[0] >= 0.6, "an approach, not a hover"


def _write(tmp_path, doc) -> str:
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


BASE = {"name": "m", "seed": 1, "split": "val", "worlds": ["pool"], "waters": ["clear", "turbid"], "groups": {"a": {"objects": ["can"]}}}


def test_groups_and_water_classes_set_any_spec_field(tmp_path):
    doc = BASE | {"groups": {"a": {"objects": ["can"]}, "b": {"objects": ["box", "amphora"], "frames_per_scene": 7}},
                  "cell": {"scenes": 3}, "by_water": {"turbid": {"scenes": 5}}}  # fmt: skip
    cells = {c.key: c.spec for c in load_matrix(_write(tmp_path, doc))[1]}
    assert set(cells) == {"pool-clear-a", "pool-clear-b", "pool-turbid-a", "pool-turbid-b"}
    assert cells["pool-clear-b"].frames_per_scene == 7 and cells["pool-clear-a"].frames_per_scene == 10
    assert cells["pool-turbid-a"].scenes == 5 and cells["pool-clear-a"].scenes == 3
    assert cells["pool-clear-a"].seed != cells["pool-turbid-a"].seed
    # a cell's seed depends on its names, not on what else the matrix lists
    alone = load_matrix(_write(tmp_path, BASE | {"waters": ["turbid"]}))[1][0]
    assert alone.spec.seed == cells["pool-turbid-a"].seed


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"groups": {"a": {"objects": ["can"], "world": "seabed"}}}, "sets \\['world'\\]"),
        ({"by_water": {"extreme": {"scenes": 2}}}, "does not list"),
        ({"groups": {"A b": {"objects": ["can"]}}}, "group names"),
        ({"groups": {"a": {"objects": ["no_such_object"]}}}, "no_such_object"),
        ({"cell": {"scenes": 0}}, "scenes must be at least 1"),
        ({"waters": []}, "at least one"),
        ({"colour": "red"}, "invalid matrix"),
    ],
)
def test_bad_matrices_name_the_file_and_the_problem(tmp_path, change, message):
    path = _write(tmp_path, BASE | change)
    with pytest.raises(MarisError, match=message) as caught:
        load_matrix(path)
    assert str(path) in str(caught.value)


def test_a_resumed_generation_refuses_a_changed_matrix(tmp_path):
    doc = BASE | {"waters": ["clear"], "cell": {"scenes": 1, "frames_per_scene": 1}}
    path = _write(tmp_path, doc)
    out = tmp_path / "out"
    (out / "pool-clear-a").mkdir(parents=True)
    (out / "pool-clear-a" / "spec.yaml").write_text("name: something else\n")
    with pytest.raises(MarisError, match="different description"):
        generate_matrix(path, out)
    with pytest.raises(MarisError, match="not found"):
        load_matrix(tmp_path / "missing.yaml")
    assert expand  # the expansion is public for the lead's bench


@pytest.mark.slow
def test_a_tiny_matrix_generates_and_evaluates_end_to_end(tmp_path):
    """2 worlds x 2 waters x 1 group, 1 scene x 4 frames per cell, through the real generator and the tracker."""
    from maris_vision.datasets.evaluate import evaluate
    from maris_vision.datasets.matrix_eval import benchmark_section, evaluate_matrix

    doc = {"name": "tiny", "seed": 5, "split": "val", "worlds": ["pool", "seabed"], "waters": ["coastal", "extreme"],
           "groups": {"library": {"objects": ["pipe_orange"]}}, "cell": {"scenes": 1, "frames_per_scene": 4, "distance_m": [0.6, 1.2]}}  # fmt: skip
    path = _write(tmp_path, doc)
    data, out = tmp_path / "data", tmp_path / "eval"
    assert generate_matrix(path, data) == 4
    assert generate_matrix(path, data) == 0, "a finished matrix is not rendered again"
    report = evaluate_matrix(data, out)
    assert [(c["world"], c["water"]) for c in report["cells"]] == [("pool", "coastal"), ("pool", "extreme"), ("seabed", "coastal"), ("seabed", "extreme")]
    for cell in report["cells"]:
        assert cell["frames"] == 4 and cell["scenes"] == 1 and cell["too_small"]
        p = cell["figures"]["rbot_5cm_5deg"]
        assert p["low"] <= p["value"] <= p["high"] and p["n"] == cell["counted_frames"]
        for entry in cell["worst_scenes"]:
            assert entry["object"] == "pipe_orange" and (out / f"{cell['world']}-{cell['water']}-library" / entry["strip"]).is_file()
    assert set(report["calibration_by_water"]) == {"coastal", "extreme"}
    text = (out / "report.md").read_text()
    assert "too small to tell" in text and "| pool | coastal | 4 / 1 |" in text and (out / "reliability.png").is_file()
    assert "### Group `library`" in benchmark_section(out, tmp_path)
    from maris_vision.bench.matrix import matrix_section

    section = matrix_section(tmp_path / "benchmarks.md", 1, path, data, out)  # both resume: nothing left to render or evaluate
    assert section.startswith("## The tracker on the test matrix") and "The evaluation took" in section and "### Group `library`" in section
    # the matrix's cell gives the same answers as `maris eval` on that cell's dataset alone
    single = tmp_path / "single"
    evaluate(data / "seabed-coastal-library", single)
    rows = [[r[k] for k in ("scene_id", "im_id", "score", "R", "t")] for r in csv.DictReader((single / "results.csv").open())]
    cell_rows = [[r[k] for k in ("scene_id", "im_id", "score", "R", "t")] for r in csv.DictReader((out / "seabed-coastal-library" / "results.csv").open())]
    assert rows == cell_rows
    assert "intervals_by_water" in json.loads((single / "report.json").read_text()) and "Worst scenes" in (single / "report.md").read_text()
