"""A ChArUco board as a MuJoCo body: a textured quad whose texture maps exactly onto the board geometry.

The quad's corners carry explicit texture coordinates, so a board corner at object point p (OpenCV's
board frame: origin at the pattern's top-left corner, x right, y down, printed face towards -z)
is rendered exactly where the camera model projects p. A white margin surrounds the pattern, as on
a printed board.
"""

from __future__ import annotations

import mujoco
import numpy as np

from maris_vision.calib.charuco import BoardSpec

BOARD_BODY = "charuco_board"
_PIXELS_PER_SQUARE = 120


def add_board(spec: mujoco.MjSpec, board: BoardSpec, margin_squares: float = 0.5) -> str:
    """Add the board to `spec` as a mocap body (moved by `mocap_pos`/`mocap_quat`); returns its body name."""
    pattern = board.image(_PIXELS_PER_SQUARE)
    margin_px = int(round(margin_squares * _PIXELS_PER_SQUARE))
    image = np.pad(pattern, margin_px, constant_values=255)
    height_px, width_px = image.shape
    texture = spec.add_texture(name=BOARD_BODY, type=mujoco.mjtTexture.mjTEXTURE_2D, width=width_px, height=height_px, nchannel=3)
    texture.data = np.repeat(image[:, :, None], 3, axis=2).tobytes()
    material = spec.add_material(name=BOARD_BODY, specular=0.1, shininess=0.1)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = BOARD_BODY

    margin_m = margin_squares * board.square_m
    width_m, height_m = board.size_m
    x0, y0, x1, y1 = -margin_m, -margin_m, width_m + margin_m, height_m + margin_m
    mesh = spec.add_mesh(name=BOARD_BODY)
    mesh.uservert = [x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0]
    mesh.usertexcoord = [0, 0, 1, 0, 1, 1, 0, 1]  # texture row 0 is the board's top edge (y0)
    # Wound so that the printed face's normal points along -z, towards a camera looking at it.
    mesh.userface = [0, 3, 1, 1, 3, 2]
    mesh.userfacetexcoord = [0, 3, 1, 1, 3, 2]
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # a flat quad has no volume

    body = spec.worldbody.add_body(name=BOARD_BODY, mocap=True)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=BOARD_BODY, material=BOARD_BODY, contype=0, conaffinity=0)
    return BOARD_BODY
