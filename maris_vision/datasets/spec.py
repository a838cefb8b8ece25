"""Dataset specs (`datasets/*.yaml`): what to render, typed and validated before any work starts.

A spec names the world (or a list of worlds the scenes cycle through), the objects (library
names, procedural names or mesh paths, and a `procedural` draw of many procedural objects), the
water classes and lighting modes sampled per scene, the number of scenes and frames, the camera rate, the camera-to-object
range over a sequence, the share of the object's silhouette the arm may cover and whether each
scene draws a domain randomisation (`render.domain_randomisation`). Unknown keys,
wrong types, unknown names and ranges the cameras cannot satisfy are errors naming the file.
"""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np
import yaml

from maris_vision.errors import MarisError, one_line
from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import FAMILIES, HELD_OUT_FAMILIES, family_of, parse_name, procedural_name
from maris_vision.paths import DATASETS_DIR
from maris_vision.render.stereo import LIGHTING_MODES
from maris_vision.render.water import load_water_class
from maris_vision.render.world import world_file

# Closest and farthest camera-to-object range the generator can frame: nearer, the hull meets the
# floor; farther, the stereo pair's depth noise (Z^2) makes the ground truth pointless for grasping.
RANGE_LIMITS_M = (0.4, 3.0)
# Procedural seeds come from one block per split, so train, val and test never share a shape.
SEED_BLOCK = 1_000_000
SPLIT_SEED_BLOCKS = {"train": 0, "val": 1, "test": 2}


class ProceduralDraw(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """`per_family` procedural objects of each family, their seeds drawn from the spec's seed and split."""

    families: list[str]
    per_family: int = 1


class DatasetSpec(msgspec.Struct, forbid_unknown_fields=True, kw_only=True, frozen=True):
    """A dataset to generate; every key but `name`, `seed` and `objects` (or `procedural`) has a default.

    After loading, `objects` holds the procedural draw's names too (after those listed); scene i
    shows objects[i % len(objects)]. Water, lighting and world cycle too: see `generator.plan_scene`.
    """

    name: str
    seed: int
    objects: list[str] = msgspec.field(default_factory=list)
    procedural: ProceduralDraw | None = None
    split: str = "test"
    world: str | list[str] = "pool"
    water: list[str] = msgspec.field(default_factory=lambda: ["clear", "coastal", "turbid"])
    lighting: list[str] = msgspec.field(default_factory=lambda: ["static"])
    scenes: int = 1
    frames_per_scene: int = 10
    camera_rate_hz: float = 10.0
    distance_m: tuple[float, float] = (0.5, 2.0)
    arm_occlusion: tuple[float, float] = (0.0, 0.5)
    nav_noise_m: float = 0.02  # navigation position noise (1 sigma), as a DVL/USBL filter gives
    nav_noise_deg: float = 0.5  # navigation attitude noise (1 sigma)
    domain_randomisation: bool = False  # per scene: floor, object finish, backscatter colour, lamps, exposure

    @property
    def worlds(self) -> list[str]:
        """The worlds the scenes cycle through: `world`, or each world it lists."""
        return [self.world] if isinstance(self.world, str) else list(self.world)


def datasets_file(path: str | Path, what: str) -> Path:
    """The YAML file meant by a path, or by a name under `datasets/`; MarisError "<what> not found"."""
    path = Path(path)
    if not path.suffix and not path.exists():
        path = DATASETS_DIR / f"{path}.yaml"
    if not path.is_file():
        raise MarisError(f"{what} not found", path)
    return path


def load_spec(path: str | Path) -> DatasetSpec:
    """Read and validate a spec: a path, or a name under `datasets/`."""
    path = datasets_file(path, "dataset spec")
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
    objects = [_relative(obj, path) for obj in spec.objects]
    if spec.procedural is not None:
        objects += procedural_objects(spec, path)
    spec = msgspec.structs.replace(spec, objects=objects)
    _check(spec, path)
    return spec


def procedural_objects(spec: DatasetSpec, path: Path) -> list[str]:
    """The names a spec's procedural draw expands to, families interleaved (scenes cycle through them).

    Each family's seeds are drawn without repetition from the split's block, seeded by the
    spec's seed and the family's place in FAMILIES: the same spec always names the same shapes.
    """
    draw = spec.procedural
    if draw.per_family < 1:
        raise MarisError(f"procedural.per_family must be at least 1, got {draw.per_family}", path)
    if not draw.families:
        raise MarisError("procedural.families must list at least one family", path)
    unknown = [f for f in draw.families if f not in FAMILIES]
    if unknown:
        raise MarisError(f"procedural.families: unknown {unknown}; families: {list(FAMILIES)}", path)
    start = _seed_block(spec, path)
    seeds = {
        f: start + np.random.default_rng([spec.seed, list(FAMILIES).index(f)]).choice(SEED_BLOCK, draw.per_family, replace=False)
        for f in draw.families
    }
    return [procedural_name(f, int(seeds[f][i])) for i in range(draw.per_family) for f in draw.families]


def _seed_block(spec: DatasetSpec, path: Path) -> int:
    """The first procedural seed of the spec's split."""
    if spec.split not in SPLIT_SEED_BLOCKS:
        raise MarisError(f"split '{spec.split}' has no procedural seed block; one of {list(SPLIT_SEED_BLOCKS)} draws procedural objects", path)
    return SPLIT_SEED_BLOCKS[spec.split] * SEED_BLOCK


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
            raise MarisError(f"{key} must list at least one entry" + (" (or give procedural)" if key == "objects" else ""), path)
    _check_procedural(spec, path)
    unknown = [mode for mode in spec.lighting if mode not in LIGHTING_MODES]
    if unknown:
        raise MarisError(f"unknown lighting {unknown}; known: {list(LIGHTING_MODES)}", path)
    if spec.nav_noise_m < 0 or spec.nav_noise_deg < 0:
        raise MarisError("navigation noise must be non-negative", path)
    # Names resolve now, so a typo fails before an hour of rendering, each naming its own file.
    if not spec.worlds:
        raise MarisError("world must name a world or list at least one", path)
    for world in spec.worlds:
        world_file(world)
    for water in spec.water:
        load_water_class(water)
    for obj in spec.objects:
        load_object(obj)


def _check_procedural(spec: DatasetSpec, path: Path) -> None:
    """Procedural names: valid, seeds in the split's block, and no held-out family in training."""
    for name in spec.objects:
        family = family_of(name)
        if family is None:
            continue
        try:
            _, seed = parse_name(name)
        except MarisError as exc:
            raise MarisError(str(exc), path) from exc
        if spec.split == "train" and family in HELD_OUT_FAMILIES:
            raise MarisError(
                f"{name}: family '{family}' is held out of training (held out: {', '.join(HELD_OUT_FAMILIES)}); "
                "a train spec must not draw it",
                path,
            )
        start = _seed_block(spec, path)
        if not start <= seed < start + SEED_BLOCK:
            raise MarisError(f"{name}: a {spec.split} spec takes procedural seeds in [{start}, {start + SEED_BLOCK})", path)


def _relative(name_or_path: str, spec_path: Path) -> str:
    """An object given as a relative mesh path is relative to the spec's folder."""
    candidate = spec_path.parent / name_or_path
    return str(candidate) if Path(name_or_path).suffix and candidate.exists() else name_or_path
