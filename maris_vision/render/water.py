"""Water classes: published water types as distributions of image-formation coefficients.

A class (`render/water/<name>.yaml`) spans a range of Jerlov types; it gives, per colour channel
(R, G, B), ranges for the direct-signal attenuation `beta_D`, the backscatter coefficient
`beta_B` (both 1/m) and the veiling light `B_inf` (linear RGB), and ranges for forward-scatter
strength and marine-snow density. `WaterClass.sample(rng)` draws one `WaterParams`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from maris_vision.errors import MarisError, one_line
from maris_vision.paths import WATER_DIR

log = logging.getLogger(__name__)

WATER_CLASSES: tuple[str, ...] = ("clear", "coastal", "turbid", "extreme")

# Keys holding per-channel (R, G, B) ranges, and keys holding scalar ranges.
CHANNEL_KEYS: tuple[str, ...] = ("beta_D", "beta_B", "B_inf")
SCALAR_KEYS: tuple[str, ...] = ("forward_scatter", "marine_snow_density")
_TEXT_KEYS = ("name", "jerlov_types", "sources")
_ALLOWED_KEYS = frozenset(_TEXT_KEYS + CHANNEL_KEYS + SCALAR_KEYS)

# Share of each sampled value that follows one class-wide draw. Particle load drives attenuation,
# backscatter, forward scatter and snow together, so they co-vary; the independent rest lets the
# channel ratios vary as dissolved matter and particles vary separately. Ambient brightness gets
# its own shared draw for B_inf. A convex mix of two U(0,1) draws stays inside the YAML range.
_SHARED_SHARE = 0.7


def _readonly(values: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Float copy of `values` with the given shape, made read-only so frozen params stay frozen."""
    arr = np.array(values, dtype=float).reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class WaterParams:
    """One water sample: per-channel coefficients (R, G, B) and scalar scattering parameters."""

    name: str
    beta_D: NDArray[np.float64]  # direct-signal attenuation, 1/m, shape (3,)
    beta_B: NDArray[np.float64]  # backscatter coefficient, 1/m, shape (3,)
    B_inf: NDArray[np.float64]  # veiling light, linear RGB 0..1, shape (3,)
    forward_scatter: float  # fraction of the direct signal blurred per metre of range, 1/m
    marine_snow_density: float  # particles per m^3

    def __post_init__(self) -> None:
        for key in CHANNEL_KEYS:
            object.__setattr__(self, key, _readonly(getattr(self, key), (3,)))
        for key in SCALAR_KEYS:
            object.__setattr__(self, key, float(getattr(self, key)))
        # Zero attenuation would make exp(-beta * inf) undefined for background pixels; no water has it.
        if np.any(self.beta_D <= 0) or np.any(self.beta_B <= 0):
            raise ValueError(f"water {self.name!r}: beta_D and beta_B must be positive")


@dataclass(frozen=True, eq=False)
class WaterClass:
    """A named distribution of `WaterParams`: [low, high] per coefficient, from one YAML file."""

    name: str
    jerlov_types: tuple[str, ...]
    sources: tuple[str, ...]
    path: Path
    # key -> (low, high); arrays of shape (3,) for CHANNEL_KEYS, shape () for SCALAR_KEYS
    ranges: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = field(repr=False)

    def sample(self, rng: np.random.Generator) -> WaterParams:
        """Draw one water sample from this class's ranges."""
        turbidity, brightness = rng.random(2)
        values: dict[str, Any] = {}
        for key in CHANNEL_KEYS + SCALAR_KEYS:
            low, high = self.ranges[key]
            shared = brightness if key == "B_inf" else turbidity
            share = _SHARED_SHARE * shared + (1.0 - _SHARED_SHARE) * rng.random(low.shape)
            values[key] = low + (high - low) * share
        return WaterParams(name=self.name, **values)


def load_water_class(name_or_path: str | Path) -> WaterClass:
    """Load a water class by name (a file under `paths.WATER_DIR`) or from a YAML path."""
    path = _resolve(name_or_path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise MarisError(f"cannot read water class file: {exc.strerror}", path) from exc
    except yaml.YAMLError as exc:
        raise MarisError(f"malformed YAML: {one_line(exc)}", path) from exc
    water = _parse(doc, path)
    log.debug("loaded water class %s (Jerlov %s) from %s", water.name, ", ".join(water.jerlov_types), path)
    return water


def _resolve(name_or_path: str | Path) -> Path:
    """File of a class name or path; a bare name must be one of the YAML files in WATER_DIR."""
    text = str(name_or_path)
    is_name = isinstance(name_or_path, str) and Path(text).suffix == "" and Path(text).name == text
    if not is_name:
        path = Path(name_or_path)
        if not path.is_file():
            raise MarisError("water class file not found", path)
        return path
    path = WATER_DIR / f"{text}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in WATER_DIR.glob("*.yaml")) or list(WATER_CLASSES)
        raise MarisError(f"unknown water class {text!r} (known: {', '.join(known)})", path)
    return path


def _parse(doc: Any, path: Path) -> WaterClass:
    """Validate a loaded YAML document and build the class; every problem names the file."""
    if not isinstance(doc, dict):
        raise MarisError("expected a mapping of water-class keys at the top level", path)
    missing = sorted(_ALLOWED_KEYS - doc.keys())
    if missing:
        raise MarisError(f"missing key(s): {', '.join(missing)}", path)
    unknown = sorted(str(k) for k in doc.keys() - _ALLOWED_KEYS)
    if unknown:
        raise MarisError(f"unknown key(s): {', '.join(unknown)} (allowed: {', '.join(sorted(_ALLOWED_KEYS))})", path)
    name = doc["name"]
    if not isinstance(name, str) or not name:
        raise MarisError("'name' must be a non-empty string", path)
    ranges = {key: _channel_range(doc[key], key, path) for key in CHANNEL_KEYS}
    ranges |= {key: _scalar_range(doc[key], key, path) for key in SCALAR_KEYS}
    for key in ("beta_D", "beta_B"):
        if np.any(ranges[key][0] <= 0.0):
            low = ranges[key][0].tolist()
            raise MarisError(f"'{key}' must be positive (all water attenuates), got low {low}", path)
    if np.any(ranges["B_inf"][1] > 1.0):
        raise MarisError("'B_inf' is linear RGB and must lie in [0, 1]", path)
    return WaterClass(
        name=name,
        jerlov_types=_strings(doc["jerlov_types"], "jerlov_types", path),
        sources=_strings(doc["sources"], "sources", path),
        path=path,
        ranges=ranges,
    )


def _strings(value: Any, key: str, path: Path) -> tuple[str, ...]:
    """A non-empty list of strings (Jerlov type names, citations)."""
    if not isinstance(value, list) or not value or not all(isinstance(v, (str, int)) for v in value):
        raise MarisError(f"'{key}' must be a non-empty list of strings", path)
    return tuple(str(v) for v in value)


def _channel_range(value: Any, key: str, path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-channel range `{low: [R, G, B], high: [R, G, B]}`."""
    if not isinstance(value, dict) or set(value) != {"low", "high"}:
        raise MarisError(f"'{key}' must be a mapping with exactly the keys 'low' and 'high'", path)
    low = _numbers(value["low"], f"{key}.low", (3,), path)
    high = _numbers(value["high"], f"{key}.high", (3,), path)
    return _ordered(low, high, key, path)


def _scalar_range(value: Any, key: str, path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Scalar range `[low, high]`."""
    bounds = _numbers(value, key, (2,), path)
    return _ordered(bounds[0], bounds[1], key, path)


def _numbers(value: Any, key: str, shape: tuple[int, ...], path: Path) -> NDArray[np.float64]:
    """Finite, non-negative numbers of the given shape."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise MarisError(f"'{key}' must be numbers, got {value!r}", path) from exc
    if arr.shape != shape:
        raise MarisError(f"'{key}' must have {shape[0]} values, got shape {arr.shape}", path)
    if not np.all(np.isfinite(arr)):
        raise MarisError(f"'{key}' must be finite, got {value!r}", path)
    if np.any(arr < 0.0):
        raise MarisError(f"'{key}' must be non-negative, got {value!r}", path)
    return arr


def _ordered(
    low: NDArray[np.float64], high: NDArray[np.float64], key: str, path: Path
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(low, high) after checking low <= high element-wise."""
    if np.any(low > high):
        raise MarisError(f"'{key}': low {low.tolist()} exceeds high {high.tolist()}", path)
    return _readonly(low, low.shape), _readonly(high, high.shape)
