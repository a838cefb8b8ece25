"""Evaluation matrices (`datasets/matrix_*.yaml`): worlds x water classes x object groups, one dataset per cell.

A matrix file names its split (`val`: tune on it; `test`: report on it, never tune), a seed, the
worlds, the water classes, the object groups and the DatasetSpec fields every cell shares (`cell`)
or that differ per water class (`by_water`). A group is data: the DatasetSpec fields it sets (its
objects, or whatever a spec can say), passed through as they are. Each cell expands to one
DatasetSpec whose seed is derived from the matrix seed and the cell's names, so a cell's scenes do
not depend on which other cells the matrix lists, and two matrices with different seeds share none.

`maris matrix generate` renders every cell into `OUT/<world>-<water>-<group>/` through the dataset
generator (resumable: finished scenes, hence finished cells, are not rendered again); each cell's
expanded spec is written beside its data as `spec.yaml`.
"""

from __future__ import annotations

import hashlib
import logging
import re
from dataclasses import dataclass
from pathlib import Path

import msgspec
import yaml

from maris_vision.datasets.spec import DatasetSpec, datasets_file, spec_from_dict
from maris_vision.errors import MarisError, one_line

log = logging.getLogger(__name__)

CELL_SPEC = "spec.yaml"  # a cell's expanded DatasetSpec, beside its data
MATRIX_FILE = "matrix.yaml"  # the matrix a generated directory was expanded from
# Keys a cell's position in the matrix sets; `cell`, `by_water` and groups may not set them.
CELL_KEYS = ("name", "seed", "split", "world", "water")
GROUP_NAME = re.compile(r"^[a-z0-9_]+$")


class MatrixSpec(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """A matrix of datasets: every (world, water, group) combination is one cell."""

    name: str
    seed: int
    split: str
    worlds: list[str]
    waters: list[str]
    groups: dict[str, dict]
    cell: dict = msgspec.field(default_factory=dict)
    by_water: dict[str, dict] = msgspec.field(default_factory=dict)


@dataclass(frozen=True)
class MatrixCell:
    """One cell of a matrix and the dataset it is."""

    world: str
    water: str
    group: str
    spec: DatasetSpec

    @property
    def key(self) -> str:
        """The cell's directory name: `<world>-<water>-<group>`."""
        return f"{self.world}-{self.water}-{self.group}"


def cell_seed(matrix_seed: int, world: str, water: str, group: str) -> int:
    """A cell's dataset seed: a hash of the matrix seed and the cell's names (31 bits, as numpy takes any)."""
    digest = hashlib.blake2b(f"{matrix_seed}/{world}/{water}/{group}".encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big") >> 33


def load_matrix(path: str | Path) -> tuple[MatrixSpec, list[MatrixCell]]:
    """Read a matrix (a path, or a name under `datasets/`) and expand it into its cells, each spec validated."""
    path = datasets_file(path, "matrix file")
    try:
        matrix = msgspec.convert(yaml.safe_load(path.read_text()), MatrixSpec, strict=False)
    except yaml.YAMLError as exc:
        raise MarisError(f"malformed YAML: {one_line(exc)}", path) from exc
    except msgspec.ValidationError as exc:
        raise MarisError(f"invalid matrix: {exc}", path) from exc
    return matrix, expand(matrix, path)


def expand(matrix: MatrixSpec, path: Path) -> list[MatrixCell]:
    """Every cell's DatasetSpec: the shared fields, then the water class's, then the group's."""
    for key in ("worlds", "waters", "groups"):
        if not getattr(matrix, key):
            raise MarisError(f"{key} must list at least one entry", path)
    if matrix.seed < 0:
        raise MarisError(f"seed must be non-negative, got {matrix.seed}", path)
    unknown = sorted(set(matrix.by_water) - set(matrix.waters))
    if unknown:
        raise MarisError(f"by_water names water classes the matrix does not list: {unknown}", path)
    fixed = {"cell": matrix.cell, **{f"by_water {w}": v for w, v in matrix.by_water.items()}}
    fixed |= {f"group {g}": v for g, v in matrix.groups.items()}
    for where, fields in fixed.items():
        if not isinstance(fields, dict):
            raise MarisError(f"{where} must map DatasetSpec fields to values", path)
        clash = sorted(set(fields) & set(CELL_KEYS))
        if clash:
            raise MarisError(f"{where} sets {clash}, which the matrix sets per cell", path)
    bad = [g for g in matrix.groups if not GROUP_NAME.match(g)]
    if bad:
        raise MarisError(f"group names must be lower-case letters, digits and underscores: {bad}", path)
    cells = []
    for world in matrix.worlds:
        for water in matrix.waters:
            for group, fields in matrix.groups.items():
                doc = {
                    **matrix.cell, **matrix.by_water.get(water, {}), **fields,
                    "name": f"{matrix.name}/{world}-{water}-{group}", "seed": cell_seed(matrix.seed, world, water, group),
                    "split": matrix.split, "world": world, "water": [water],
                }  # fmt: skip
                try:
                    spec = spec_from_dict(doc, path)
                except MarisError as exc:
                    if str(path) in str(exc):
                        raise
                    raise MarisError(f"cell {world}-{water}-{group}: {exc}", path) from exc
                cells.append(MatrixCell(world, water, group, spec))
    return cells


def generate_matrix(path: str | Path, out_dir: str | Path, workers: int = 1, ray_address: str | None = None) -> int:
    """Render every unfinished cell of a matrix into `out_dir/<cell>/`; returns the number of scenes rendered now."""
    from maris_vision.datasets.generator import generate  # the renderer loads only when a matrix is generated

    matrix, cells = load_matrix(path)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_once(out_dir / MATRIX_FILE, yaml.safe_dump(msgspec.to_builtins(matrix), sort_keys=False), "the matrix")
    rendered = 0
    for cell in cells:
        cell_dir = out_dir / cell.key
        cell_dir.mkdir(exist_ok=True)
        spec_path = cell_dir / CELL_SPEC
        _write_once(spec_path, yaml.safe_dump(msgspec.to_builtins(cell.spec), sort_keys=False), f"cell {cell.key}")
        rendered += generate(spec_path, cell_dir, workers=workers, ray_address=ray_address)
    log.info("matrix %s: %d cells, %d scenes rendered now", matrix.name, len(cells), rendered)
    return rendered


def _write_once(path: Path, text: str, what: str) -> None:
    """Write `text`, or find it there already: a resumed run must continue the same matrix, not mix two."""
    if path.is_file() and path.read_text() != text:
        raise MarisError(f"{what} was generated from a different description than now; resume with the same file or use a new --out", path)
    path.write_text(text)


def generated_cells(matrix_dir: str | Path) -> tuple[MatrixSpec, list[MatrixCell]]:
    """The matrix a directory was generated from and its cells, each with the spec its data was rendered from."""
    from maris_vision.datasets.spec import load_spec

    matrix_dir = Path(matrix_dir)
    path = matrix_dir / MATRIX_FILE
    if not path.is_file():
        raise MarisError(f"not a generated matrix (no {MATRIX_FILE}; run `maris matrix generate` first)", matrix_dir)
    matrix = msgspec.convert(yaml.safe_load(path.read_text()), MatrixSpec)
    cells = []
    for world in matrix.worlds:
        for water in matrix.waters:
            for group in matrix.groups:
                spec_path = matrix_dir / f"{world}-{water}-{group}" / CELL_SPEC
                if not spec_path.is_file():
                    raise MarisError(f"cell {spec_path.parent.name} was never generated", matrix_dir)
                cells.append(MatrixCell(world, water, group, load_spec(spec_path)))
    return matrix, cells
