"""maris-vision: stereo vision perception for underwater grasping, with its simulated world."""

import os

# Render headless by default: MuJoCo picks its GL backend when first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
