"""A contact sheet of a spec's frames, one per world x water class: docs/images/train_sea_samples.png.

    python scripts/train_sea_contact_sheet.py [--spec train_sea] [--out docs/images/train_sea_samples.png]

Each tile is the left camera's image of frame 4 (the arm mostly still aside) of the first scene of
that world and water in one lighting mode (the modes alternate across the tiles), exactly as
`maris dataset generate` renders it, labelled with its scene, object and the main domain
randomisation draws (exposure, floor brightness, fouling).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from maris_vision.datasets.generator import SceneRenderer, plan_scene
from maris_vision.datasets.spec import load_spec

TILE_PX = (400, 300)
FRAME = 4


def tile(spec_name: str, scene_id: int) -> np.ndarray:
    """The labelled left image (BGR) of the scene's frame FRAME."""
    spec = load_spec(spec_name)
    plan = plan_scene(spec, scene_id)
    scene = SceneRenderer(spec, plan)
    try:
        frame, _, _ = scene.frame(min(FRAME, spec.frames_per_scene - 1))
    finally:
        scene.close()
    image = cv2.cvtColor(cv2.resize(frame.left.rgb, TILE_PX, interpolation=cv2.INTER_AREA), cv2.COLOR_RGB2BGR)
    lines = [f"{scene_id}: {plan.world}, {plan.water}, {plan.lighting}", plan.object_name.removeprefix("procedural:")]
    if scene.randomisation is not None:
        r = scene.randomisation
        lines.append(f"exp {r.exposure:.2f} floor {np.mean(r.floor_gain):.2f} foul {r.fouling:.2f}")
    cv2.rectangle(image, (0, 0), (TILE_PX[0] - 1, 8 + 16 * len(lines)), (0, 0, 0), cv2.FILLED)
    for k, text in enumerate(lines):
        cv2.putText(image, text, (6, 16 + 16 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1, cv2.LINE_AA)
    return image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="train_sea", help="a spec name or path")
    parser.add_argument("--out", type=Path, default=Path("docs/images/train_sea_samples.png"))
    args = parser.parse_args()
    spec = load_spec(args.spec)
    first = {}
    for scene_id in range(spec.scenes):
        plan = plan_scene(spec, scene_id)
        first.setdefault((plan.world, plan.water, plan.lighting), scene_id)
    rows = []
    for i, world in enumerate(spec.worlds):
        keys = [(world, water, spec.lighting[(i + j) % len(spec.lighting)]) for j, water in enumerate(spec.water)]
        rows.append(np.hstack([tile(args.spec, first[key]) for key in keys if key in first]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), np.vstack(rows))


if __name__ == "__main__":
    main()
