"""`make lint` fails on what it is there to catch: an import across the layers, a cycle between siblings, an unused import.

Each case copies the package's sources to a temporary directory, breaks one rule there and runs
lint-imports with the project's contracts (pyproject.toml) on the copy; the contract must fail and
name the import. The unchanged copy must not report that import, so each failure is the one added.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = REPO / "pyproject.toml"
BIN = Path(sys.executable).parent


def _copy_sources(root: Path) -> Path:
    """The package's Python sources (no weights, no caches) copied under `root`; the copy's path."""

    def ignore(folder: str, names: list[str]) -> list[str]:
        return [n for n in names if n == "__pycache__" or ((Path(folder) / n).is_file() and not n.endswith(".py"))]

    return Path(shutil.copytree(REPO / "maris_vision", root / "maris_vision", ignore=ignore))


@pytest.fixture
def package(tmp_path: Path) -> Path:
    """A copy of the package's sources, importable from `tmp_path` (the directory lint-imports runs in)."""
    return _copy_sources(tmp_path)


def _lint_imports(package: Path) -> subprocess.CompletedProcess:
    """lint-imports with the project's contracts on the copy `package` (first on the path, and the working directory)."""
    env = os.environ | {"PYTHONPATH": str(package.parent)}
    return subprocess.run([str(BIN / "lint-imports"), str(PYPROJECT), "--no-cache"], cwd=package.parent, env=env, capture_output=True, text=True, timeout=120)


def _add_import(module: Path, statement: str) -> None:
    module.write_text(module.read_text() + f"\n{statement}  # noqa: E402, F401\n")


def _broken(package: Path, contract: str, line: str) -> None:
    """lint-imports fails on `package`, reports `contract` broken, and names `line` (absent from the unchanged sources' report)."""
    result = _lint_imports(package)
    report = result.stdout + result.stderr
    assert result.returncode != 0, report
    assert f"{contract} BROKEN" in report, report
    assert line in report, report


@pytest.fixture(scope="module")
def unchanged_report(tmp_path_factory) -> str:
    """lint-imports' report on an unchanged copy."""
    result = _lint_imports(_copy_sources(tmp_path_factory.mktemp("unchanged")))
    assert "Contracts:" in result.stdout, result.stdout + result.stderr  # it ran and checked the contracts
    return result.stdout


def test_perception_importing_render_breaks_its_contract(package, unchanged_report):
    _add_import(package / "perception" / "quality.py", "import maris_vision.render.water")
    line = "maris_vision.perception.quality -> maris_vision.render.water"
    assert line not in unchanged_report
    _broken(package, "perception never imports render, datasets, service or sim", line)
    _broken(package, "Layers: each imports only the layers below it", line)


def test_a_basic_module_importing_control_breaks_the_layers(package, unchanged_report):
    _add_import(package / "geometry.py", "import maris_vision.control.tpc")
    assert "maris_vision.geometry is not allowed to import maris_vision.control" not in unchanged_report
    _broken(package, "Layers: each imports only the layers below it", "maris_vision.geometry is not allowed to import maris_vision.control")


def test_control_importing_perception_breaks_their_independence(package, unchanged_report):
    _add_import(package / "control" / "tpc.py", "import maris_vision.perception.quality")
    line = "maris_vision.control.tpc -> maris_vision.perception.quality"
    assert line not in unchanged_report
    _broken(package, "Layers: each imports only the layers below it", line)


def test_control_importing_sim_breaks_its_contract(package, unchanged_report):
    _add_import(package / "control" / "mission.py", "import maris_vision.sim.dcl")
    line = "maris_vision.control.mission -> maris_vision.sim.dcl"
    assert line not in unchanged_report
    _broken(package, "control never imports sim", line)


def test_two_siblings_importing_each_other_break_the_acyclic_contract(package, unchanged_report):
    (package / "calib" / "first.py").write_text('"""One of two siblings."""\n\nimport maris_vision.calib.second  # noqa: F401\n')
    (package / "calib" / "second.py").write_text('"""The other."""\n\nimport maris_vision.calib.first  # noqa: F401\n')
    assert "No cycles are allowed in maris_vision.calib." not in unchanged_report
    _broken(package, "No two sibling modules import each other, at any depth", "No cycles are allowed in maris_vision.calib.")


def test_a_module_outside_every_layer_breaks_the_layers(package, unchanged_report):
    (package / "misc.py").write_text('"""A module nobody placed in a layer."""\n')
    _broken(package, "Layers: each imports only the layers below it", "- maris_vision.misc")


def _ruff(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / "ruff"), "check", "--no-cache", "--config", str(PYPROJECT), str(path)], capture_output=True, text=True, timeout=60)


def test_ruff_fails_on_an_unused_import_and_passes_without_it(tmp_path):
    module = tmp_path / "module.py"
    module.write_text('"""A module."""\n\nimport os\n\n\ndef cwd() -> str:\n    return os.getcwd()\n')
    assert _ruff(module).returncode == 0, _ruff(module).stdout
    module.write_text('"""A module."""\n\nimport os\nimport sys\n\n\ndef cwd() -> str:\n    return os.getcwd()\n')
    result = _ruff(module)
    assert result.returncode != 0 and "F401" in result.stdout and "`sys` imported but unused" in result.stdout, result.stdout
