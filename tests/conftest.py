"""Test session set-up: headless rendering for every test, whatever imports mujoco first."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
