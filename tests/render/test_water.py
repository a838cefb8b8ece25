"""Water classes: the presets, their sampling and the error messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from maris_vision.errors import MarisError
from maris_vision.paths import WATER_DIR
from maris_vision.render.water import WATER_CLASSES, load_water_class


@pytest.mark.parametrize("name", WATER_CLASSES)
def test_samples_lie_in_the_yaml_ranges(name):
    doc = yaml.safe_load((WATER_DIR / f"{name}.yaml").read_text())
    water = load_water_class(name)
    assert water.name == name and water.sources and water.jerlov_types
    rng = np.random.default_rng(0)
    for _ in range(200):
        params = water.sample(rng)
        assert params.name == name
        for key in ("beta_D", "beta_B", "B_inf"):
            value = getattr(params, key)
            assert value.shape == (3,)
            assert np.all(value >= doc[key]["low"]) and np.all(value <= doc[key]["high"])
        for key in ("forward_scatter", "marine_snow_density"):
            low, high = doc[key]
            assert low <= getattr(params, key) <= high


def test_classes_are_ordered_by_turbidity():
    def mean_beta(name: str) -> float:
        low, high = load_water_class(name).ranges["beta_D"]
        return float(np.mean(low + high) / 2)

    betas = [mean_beta(name) for name in WATER_CLASSES]
    assert WATER_CLASSES == ("clear", "coastal", "turbid", "extreme")
    assert betas == sorted(betas) and len(set(betas)) == 4


def test_oceanic_veil_is_blue_and_turbid_veil_green():
    assert np.argmax(sum(load_water_class("clear").ranges["B_inf"])) == 2
    assert np.argmax(sum(load_water_class("turbid").ranges["B_inf"])) == 1


def test_load_by_path(tmp_path: Path):
    path = tmp_path / "mine.yaml"
    path.write_text((WATER_DIR / "coastal.yaml").read_text())
    assert load_water_class(path).path == path


def _broken(tmp_path: Path, edit) -> Path:
    doc = yaml.safe_load((WATER_DIR / "clear.yaml").read_text())
    edit(doc)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (lambda doc: doc.pop("beta_B"), "missing key"),
        (lambda doc: doc["beta_D"].update(low=[0.1, 0.2]), "3 values"),
        (lambda doc: doc["beta_B"]["low"].__setitem__(0, -0.1), "non-negative"),
        (lambda doc: doc.update(forward_scatter=[0.5, 0.1]), "exceeds"),
        (lambda doc: doc.update(colour="blue"), "unknown key"),
    ],
)
def test_bad_yaml_names_the_file_and_the_problem(tmp_path: Path, edit, problem):
    path = _broken(tmp_path, edit)
    with pytest.raises(MarisError, match=problem) as err:
        load_water_class(path)
    assert str(path) in str(err.value)


def test_malformed_yaml_names_the_file(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("beta_D: [0.1,\n")
    with pytest.raises(MarisError, match="malformed YAML") as err:
        load_water_class(path)
    assert str(path) in str(err.value)


def test_unknown_class_name_names_the_file_it_looked_for():
    with pytest.raises(MarisError, match="unknown water class 'murky'") as err:
        load_water_class("murky")
    assert str(WATER_DIR / "murky.yaml") in str(err.value)


def test_missing_file_is_named(tmp_path: Path):
    path = tmp_path / "nowhere.yaml"
    with pytest.raises(MarisError, match="not found") as err:
        load_water_class(path)
    assert str(path) in str(err.value)
