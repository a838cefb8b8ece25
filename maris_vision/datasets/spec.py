"""Dataset specs (`datasets/*.yaml`): what to render, typed and validated before any work starts.

A spec names the world, the objects (library names or mesh paths), the water classes and lighting
modes sampled per scene, the number of scenes and frames, the camera rate, the camera-to-object
range over a sequence and the share of the object's silhouette the arm may cover. Unknown keys,
wrong types, unknown names and ranges the cameras cannot satisfy are errors naming the file.
"""

from __future__ import annotations

from pathlib import Path

import msgspec
import yaml

from maris_vision.errors import MarisError, one_line
from maris_vision.objects.model import load_object
from maris_vision.paths import DATASETS_DIR
from maris_vision.render.stereo import LIGHTING_MODES
from maris_vision.render.water import load_water_class
from maris_vision.render.world import world_file

# Closest and farthest camera-to-object range the generator can frame: nearer, the hull meets the
# floor; farther, the stereo pair's depth noise (Z^2) makes the ground truth pointless for grasping.
RANGE_LIMITS_M = (0.4, 3.0)


class DatasetSpec(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """A dataset to generate; every key but `name`, `seed` and `objects` has a default."""

    name: str
    seed: int
    objects: list[str]
    split: str = "test"
    world: str = "pool"
    water: list[str] = msgspec.field(default_factory=lambda: ["clear", "coastal", "turbid"])
    lighting: list[str] = msgspec.field(default_factory=lambda: ["static"])
    scenes: int = 1
    frames_per_scene: int = 10
    camera_rate_hz: float = 10.0
    distance_m: tuple[float, float] = (0.5, 2.0)
    arm_occlusion: tuple[float, float] = (0.0, 0.5)
    nav_noise_m: float = 0.02  # navigation position noise (1 sigma), as a DVL/USBL filter gives
    nav_noise_deg: float = 0.5  # navigation attitude noise (1 sigma)


def load_spec(path: str | Path) -> DatasetSpec:
    """Read and validate a spec: a path, or a name under `datasets/`."""
    path = Path(path)
    if not path.suffix and not path.exists():
        path = DATASETS_DIR / f"{path}.yaml"
    if not path.is_file():
        raise MarisError("dataset spec not found", path)
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise MarisError(f"malformed YAML: {one_line(exc)}", path) from exc
    return spec_from_dict(doc, path)


def spec_from_dict(doc: object, path: Path) -> DatasetSpec:
    """Validate a spec's decoded YAML (from `path`, or a matrix cell of the matrix file `path`)."""
    try:
        spec = msgspec.convert(doc, DatasetSpec, strict=False)
    except msgspec.ValidationError as exc:
        raise MarisError(f"invalid spec: {exc}", path) from exc
    # Mesh paths in a spec are relative to the spec's folder; resolve them once, here.
    spec = msgspec.structs.replace(spec, objects=[_relative(obj, path) for obj in spec.objects])
    _check(spec, path)
    return spec


def _check(spec: DatasetSpec, path: Path) -> None:
    """Values the types cannot express: positive counts, ordered ranges, names that exist."""
    if spec.seed < 0:
        raise MarisError(f"seed must be non-negative, got {spec.seed}", path)
    for key in ("scenes", "frames_per_scene"):
        if getattr(spec, key) < 1:
            raise MarisError(f"{key} must be at least 1, got {getattr(spec, key)}", path)
    if not spec.camera_rate_hz > 0:
        raise MarisError(f"camera_rate_hz must be positive, got {spec.camera_rate_hz}", path)
    near, far = spec.distance_m
    if not RANGE_LIMITS_M[0] <= near <= far <= RANGE_LIMITS_M[1]:
        raise MarisError(
            f"distance_m {list(spec.distance_m)} cannot be framed: it must be ordered and within "
            f"{list(RANGE_LIMITS_M)} m of the cameras",
            path,
        )
    low, high = spec.arm_occlusion
    if not 0.0 <= low <= high <= 1.0:
        raise MarisError(f"arm_occlusion {list(spec.arm_occlusion)} must be ordered fractions in [0, 1]", path)
    for key in ("objects", "water", "lighting"):
        if not getattr(spec, key):
            raise MarisError(f"{key} must list at least one entry", path)
    unknown = [mode for mode in spec.lighting if mode not in LIGHTING_MODES]
    if unknown:
        raise MarisError(f"unknown lighting {unknown}; known: {list(LIGHTING_MODES)}", path)
    if spec.nav_noise_m < 0 or spec.nav_noise_deg < 0:
        raise MarisError("navigation noise must be non-negative", path)
    # Names resolve now, so a typo fails before an hour of rendering, each naming its own file.
    world_file(spec.world)
    for water in spec.water:
        load_water_class(water)
    for obj in spec.objects:
        load_object(obj)


def _relative(name_or_path: str, spec_path: Path) -> str:
    """An object given as a relative mesh path is relative to the spec's folder."""
    candidate = spec_path.parent / name_or_path
    return str(candidate) if Path(name_or_path).suffix and candidate.exists() else name_or_path
