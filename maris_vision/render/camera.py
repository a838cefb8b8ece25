"""Offscreen MuJoCo rendering of one model camera: clean RGB, planar depth and geom segmentation.

Renders headless through EGL (MUJOCO_GL=egl, set by the package). One `CameraRenderer` owns one GL
context and reuses its scene and buffers across frames, so the per-frame cost is two render passes
(colour+depth, then segmentation) and two pixel reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray


@dataclass
class CleanImages:
    """A pinhole render before water and lens: RGB (uint8), planar depth (m, inf where empty), geom ids."""

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    geom_id: NDArray[np.int32]  # -1 where no geom is seen


class CameraRenderer:
    """Renders named model cameras into numpy arrays (OpenCV row order: row 0 at the top)."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, max_geoms: int = 4000):
        if model.vis.global_.offwidth < width or model.vis.global_.offheight < height:
            model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
            model.vis.global_.offheight = max(height, model.vis.global_.offheight)
        self.model, self.width, self.height = model, width, height
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        self._scene = mujoco.MjvScene(model, maxgeom=max_geoms)
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0  # sites mark frames (thrusters, cameras, grasp): never visible
        self._perturb = mujoco.MjvPerturb()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._seg = np.empty((height, width, 3), dtype=np.uint8)
        self._zbuf = np.empty((height, width), dtype=np.float32)
        extent = model.stat.extent
        self._near = np.float32(model.vis.map.znear * extent)
        self._far = np.float32(model.vis.map.zfar * extent)

    def camera_id(self, name: str) -> int:
        """Index of a named camera in the model."""
        cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if cam < 0:
            raise KeyError(f"model has no camera named {name!r}")
        return cam

    def render(self, data: mujoco.MjData, camera_id: int) -> CleanImages:
        """Colour, depth and segmentation of one camera for the current state of `data`."""
        self._gl.make_current()
        self._camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            self.model, data, self._option, self._perturb, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        mujoco.mjr_render(self._viewport, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        rgb = np.flipud(self._rgb).copy()
        geom_id = self._render_segmentation()
        # Depth comes from the segmentation pass, so both are sampled at the same point of each pixel
        # (the colour pass is antialiased; its resolved depth would disagree on silhouettes).
        depth = self._linear_depth(np.flipud(self._zbuf))
        return CleanImages(rgb=rgb, depth=depth, geom_id=geom_id)

    def render_segmentation(self, data: mujoco.MjData, camera_id: int, geom_groups: tuple[int, ...]) -> NDArray[np.int32]:
        """Geom index per pixel with only the geoms of `geom_groups` drawn (-1: none): unoccluded silhouettes."""
        self._gl.make_current()
        self._camera.fixedcamid = camera_id
        shown = self._option.geomgroup.copy()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[list(geom_groups)] = 1
        try:
            mujoco.mjv_updateScene(
                self.model, data, self._option, self._perturb, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
            )
        finally:
            self._option.geomgroup[:] = shown
        return self._render_segmentation()

    def _linear_depth(self, zbuf: NDArray[np.float32]) -> NDArray[np.float32]:
        """Planar z in metres from the OpenGL depth buffer; the far plane (nothing hit) becomes inf."""
        near, far = self._near, self._far
        depth = near / (1.0 - zbuf * (1.0 - near / far))
        depth[zbuf >= 1.0] = np.inf
        return depth.astype(np.float32, copy=False)

    def _render_segmentation(self) -> NDArray[np.int32]:
        """Model geom index per pixel (-1: none), from MuJoCo's id-colour pass (its depth goes to _zbuf)."""
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mujoco.mjr_render(self._viewport, self._scene, self._context)
            mujoco.mjr_readPixels(self._seg, self._zbuf, self._viewport, self._context)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        seg = np.flipud(self._seg)
        scene_index = seg[..., 0].astype(np.int32) | (seg[..., 1].astype(np.int32) << 8) | (seg[..., 2].astype(np.int32) << 16)
        # A scene geom is drawn with id colour segid + 1 (0: nothing); map those back to model geoms.
        lookup = np.full(self._scene.ngeom + 1, -1, dtype=np.int32)
        for k in range(self._scene.ngeom):
            geom = self._scene.geoms[k]
            if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.segid >= 0:
                lookup[geom.segid + 1] = geom.objid
        return lookup[np.clip(scene_index, 0, self._scene.ngeom)]

    def close(self) -> None:
        """Release the GL context."""
        self._context.free()
        self._gl.free()
