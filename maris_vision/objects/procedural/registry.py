"""The procedural families by name, object names `procedural:<family>:<seed>`, and their cache.

A procedural object is named by its family and seed, e.g. `procedural:rock:20017`; the shape is
built from `numpy.random.default_rng(seed)` and written, the first time it is asked for, as
mesh.obj and object.yaml in the cache (`PROCEDURAL_OBJECTS_DIR`, under the git-ignored out/). A
folder per family and code version: a change to the families' code gets new folders instead of
stale shapes. Two processes building the same object write to their own temporary folders and
rename; the first rename wins, and both read the same bytes.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from maris_vision.errors import MarisError
from maris_vision.objects import meshing
from maris_vision.objects.meshing import dump_object_yaml, mesh_diameter, object_yaml, write_obj
from maris_vision.objects.procedural import appearance, extrusion, family, handled_box, lathe, pipe_fitting, rock, wheel
from maris_vision.objects.procedural.family import DIAMETER_RANGE_M, Family
from maris_vision.paths import PROCEDURAL_OBJECTS_DIR

log = logging.getLogger(__name__)

PREFIX = "procedural"
_MODULES = {m.FAMILY.name: m for m in (lathe, extrusion, rock, pipe_fitting, wheel, handled_box)}
FAMILIES: dict[str, Family] = {name: module.FAMILY for name, module in _MODULES.items()}
# Families no training set may draw, so that evaluation can measure shapes the network never saw:
# rocks (no symmetry, no straight edge: what a user's own debris looks like) and wheels (thin
# and see-through, nothing like the solid bodies of the other families).
HELD_OUT_FAMILIES: tuple[str, ...] = ("rock", "wheel")
_SHARED_SOURCES = (meshing, appearance, family)


def procedural_name(family_name: str, seed: int) -> str:
    """The object name of a family's shape for a seed."""
    return f"{PREFIX}:{family_name}:{seed}"


def is_procedural(name: str) -> bool:
    """Whether a name is meant as a procedural object (`procedural:...`), valid or not."""
    return str(name).startswith(f"{PREFIX}:")


def parse_name(name: str) -> tuple[str, int]:
    """(family, seed) of `procedural:<family>:<seed>`; MarisError saying what is wrong otherwise."""
    parts = str(name).split(":")
    if len(parts) != 3 or parts[0] != PREFIX:
        raise MarisError(f"'{name}' is not a procedural object name: expected {PREFIX}:<family>:<seed>")
    _, family_name, seed_text = parts
    if family_name not in FAMILIES:
        raise MarisError(f"'{name}': unknown procedural family '{family_name}'; families: {', '.join(FAMILIES)}")
    if not seed_text.isdigit():
        raise MarisError(f"'{name}': the seed must be a non-negative integer, got '{seed_text}'")
    return family_name, int(seed_text)


def family_of(name: str) -> str | None:
    """The family of a procedural object name, None for any other object (library name, mesh path)."""
    return parse_name(name)[0] if is_procedural(str(name)) else None


def build_shape(name: str) -> meshing.Shape:
    """The shape a procedural name stands for, built now (not centred; `object_yaml` centres it)."""
    family_name, seed = parse_name(name)
    shape = FAMILIES[family_name].build(np.random.default_rng(seed))
    shape.name = name
    diameter = mesh_diameter(shape.mesh.vertices)
    if not DIAMETER_RANGE_M[0] <= diameter <= DIAMETER_RANGE_M[1]:
        raise AssertionError(f"{name}: the family drew a diameter of {diameter:.3f} m, outside {DIAMETER_RANGE_M} m")
    return shape


def object_folder(name: str) -> Path:
    """The cache folder of a procedural object (it may not exist yet)."""
    family_name, seed = parse_name(name)
    return PROCEDURAL_OBJECTS_DIR / f"{family_name}-{_code_version(family_name)}" / str(seed)


def materialise(name: str) -> Path:
    """The object.yaml of a procedural object, built and written to the cache if it is not there."""
    folder = object_folder(name)
    if (folder / "object.yaml").is_file():
        return folder / "object.yaml"
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))
    try:
        write_shape(build_shape(name), staging)
        try:
            os.rename(staging, folder)
        except OSError:  # another process renamed its copy first: the same bytes are there
            if not (folder / "object.yaml").is_file():
                raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    log.info("built %s in %s", name, folder)
    return folder / "object.yaml"


def write_shape(shape: meshing.Shape, folder: Path) -> None:
    """Write a procedural shape's mesh.obj and object.yaml (with what was drawn) into `folder`."""
    info = object_yaml(shape)
    family_name, seed = parse_name(shape.name)
    info["procedural"] = {"family": family_name, "seed": seed, "kind": shape.info["kind"], "finish": shape.info["finish"]}
    write_obj(shape.mesh, folder / "mesh.obj", f"{shape.name}: generated by maris_vision.objects.procedural")
    (folder / "object.yaml").write_text(dump_object_yaml(info))


def _code_version(family_name: str) -> str:
    """A digest of the code that builds a family's shapes: its module and the shared helpers."""
    digest = hashlib.sha256()
    for module in (*_SHARED_SOURCES, _MODULES[family_name]):
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()[:12]

