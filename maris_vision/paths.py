"""Where the project's data folders live (render/, calib/, datasets/, service/, the git-ignored out/)."""

from __future__ import annotations

import os
from pathlib import Path

# The data folders sit beside the package in the repository (the project is installed editable).
# MARIS_ROOT overrides this for a relocated data tree.
PROJECT_ROOT = Path(os.environ.get("MARIS_ROOT", Path(__file__).resolve().parents[1]))
RENDER_DIR = PROJECT_ROOT / "render"
UVMS_XML = RENDER_DIR / "uvms.xml"
WORLDS_DIR = RENDER_DIR / "worlds"
OBJECTS_DIR = RENDER_DIR / "objects"
WATER_DIR = RENDER_DIR / "water"
CALIB_DIR = PROJECT_ROOT / "calib"
DEFAULT_RIG = CALIB_DIR / "maris_stereo.yaml"
DATASETS_DIR = PROJECT_ROOT / "datasets"
OUT_DIR = PROJECT_ROOT / "out"  # generated, git-ignored
PROCEDURAL_OBJECTS_DIR = OUT_DIR / "procedural_objects"  # cache of built procedural objects
