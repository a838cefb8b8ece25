"""Render every procedural family, a few seeds each, in the pool in clear water: docs/images/procedural_families.png.

    python scripts/procedural_contact_sheet.py [--seeds 4] [--out docs/images/procedural_families.png]

Each tile is the left camera's image cropped around the object (placed 1.5 m ahead, resting, the
arm stowed), labelled with its name and what was drawn.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
import yaml

from maris_vision.objects.model import load_object
from maris_vision.objects.procedural.registry import FAMILIES, procedural_name
from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.stereo import StereoRenderer
from maris_vision.render.water import load_water_class
from maris_vision.render.world import build_world, make_data, set_joint_angles
from maris_vision.robot import STOWED_POSTURE

TILE_PX = 260


def tile(name: str, seed: int) -> np.ndarray:
    """The object's crop from a clear-water pool render, labelled (BGR)."""
    world = build_world("pool", [ObjectPlacement(name, ahead=(1.5, 0.0, 0.6))], seed=seed)
    data = make_data(world)
    set_joint_angles(world.model, data, dict(STOWED_POSTURE))
    renderer = StereoRenderer(world, load_water_class("clear").sample(np.random.default_rng(seed)), seed=seed)
    try:
        left = renderer.render(data, frame_index=0).left
    finally:
        renderer.close()
    rows, cols = np.nonzero(left.labels == world.objects[0].k)
    centre = np.array([(rows.min() + rows.max()) / 2, (cols.min() + cols.max()) / 2])
    half = int(max(rows.max() - rows.min(), cols.max() - cols.min()) * 0.65) + 8
    top, left_px = (np.clip(centre - half, 0, None)).astype(int)
    crop = left.rgb[top : top + 2 * half, left_px : left_px + 2 * half]
    image = cv2.cvtColor(cv2.resize(crop, (TILE_PX, TILE_PX), interpolation=cv2.INTER_AREA), cv2.COLOR_RGB2BGR)
    drawn = yaml.safe_load((load_object(name).mesh_path.parent / "object.yaml").read_text())["procedural"]
    for y, text in ((18, name.removeprefix("procedural:")), (TILE_PX - 8, f"{drawn['kind']}, {drawn['finish']}")):
        cv2.putText(image, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(image, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4, help="seeds per family (0, 1, ...)")
    parser.add_argument("--out", type=Path, default=Path("docs/images/procedural_families.png"))
    args = parser.parse_args()
    rows = [np.hstack([tile(procedural_name(f, s), s) for s in range(args.seeds)]) for f in FAMILIES]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), np.vstack(rows))


if __name__ == "__main__":
    main()
