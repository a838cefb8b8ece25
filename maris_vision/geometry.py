"""SE(3), quaternions and pinhole projection: the project's one place for each convention.

`T_a_b` is a 4x4 homogeneous matrix mapping coordinates in frame `b` to frame `a`
(`p_a = T_a_b @ p_b`). Quaternions are `xyzw` (ROS order) everywhere outside MuJoCo and
Pinocchio; convert at their boundary with the functions here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

# MuJoCo cameras look along -z with +y up; OpenCV optical frames look along +z with +y down.
R_MJCAM_OPTICAL = np.diag([1.0, -1.0, -1.0])
T_MJCAM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])


def make_T(R: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Homogeneous 4x4 transform from a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def invert_T(T: ArrayLike) -> NDArray[np.float64]:
    """Inverse of a rigid transform without a general matrix inverse."""
    T = np.asarray(T, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    return make_T(R.T, -R.T @ t)


def transform_points(T_a_b: ArrayLike, p_b: ArrayLike) -> NDArray[np.float64]:
    """Map (N,3) points from frame b to frame a."""
    T_a_b = np.asarray(T_a_b, dtype=float)
    p_b = np.asarray(p_b, dtype=float).reshape(-1, 3)
    return p_b @ T_a_b[:3, :3].T + T_a_b[:3, 3]


def optical_from_mjcam(T_world_mjcam: ArrayLike) -> NDArray[np.float64]:
    """Pose of a camera's OpenCV optical frame from the pose of its MuJoCo camera frame."""
    return np.asarray(T_world_mjcam, dtype=float) @ T_MJCAM_OPTICAL


def quat_wxyz_to_xyzw(q_wxyz: ArrayLike) -> NDArray[np.float64]:
    """MuJoCo order (w, x, y, z) to the project's order (x, y, z, w)."""
    q = np.asarray(q_wxyz, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., :1]], axis=-1)


def quat_xyzw_to_wxyz(q_xyzw: ArrayLike) -> NDArray[np.float64]:
    """The project's order (x, y, z, w) to MuJoCo order (w, x, y, z)."""
    q = np.asarray(q_xyzw, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., :3]], axis=-1)


def matrix_from_quat_xyzw(q_xyzw: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of a unit quaternion in xyzw order (normalised first)."""
    x, y, z, w = np.asarray(q_xyzw, dtype=float) / np.linalg.norm(q_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_xyzw_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (xyzw, w >= 0) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def quat_wxyz_from_matrix(R: ArrayLike) -> NDArray[np.float64]:
    """MuJoCo-order (w, x, y, z) unit quaternion of a rotation matrix, for MjSpec and mocap poses."""
    return quat_xyzw_to_wxyz(quat_xyzw_from_matrix(R))


def matrix_from_quat_wxyz(q_wxyz: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix of a MuJoCo-order (w, x, y, z) quaternion (model or data fields)."""
    return matrix_from_quat_xyzw(quat_wxyz_to_xyzw(q_wxyz))


def rotation_about_axis(axis: ArrayLike, angle: float) -> NDArray[np.float64]:
    """Rotation matrix of `angle` radians about a (not necessarily unit) axis (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    K = skew(k / np.linalg.norm(k))
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def spread_rotations(n: int) -> NDArray[np.float64]:
    """`n` rotations (n, 3, 3) spread evenly over all orientations: Alexa's super-Fibonacci spiral on the unit
    quaternions (CVPR 2022), deterministic, with no cluster and no gap at any n."""
    phi, psi = np.sqrt(2.0), 1.533751168755204288118041  # the spiral's two irrational turn rates
    s = np.arange(n) + 0.5
    r, R = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a, b = 2 * np.pi * s / phi, 2 * np.pi * s / psi
    quaternions = np.stack([r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)], axis=1)
    return np.array([matrix_from_quat_xyzw(q) for q in quaternions]).reshape(n, 3, 3)


def perturbed_pose(T: ArrayLike, d: ArrayLike) -> NDArray[np.float64]:
    """T with d[:3] added to its position and its rotation turned by the rotation vector d[3:] in its own frame (pose noise)."""
    T, d = np.asarray(T, dtype=float), np.asarray(d, dtype=float).reshape(6)
    angle = float(np.linalg.norm(d[3:]))
    R_noise = rotation_about_axis(d[3:], angle) if angle > 0 else np.eye(3)
    return make_T(T[:3, :3] @ R_noise, T[:3, 3] + d[:3])


def skew(w: ArrayLike) -> NDArray[np.float64]:
    """The cross-product matrix [w]x, so that skew(w) @ p == cross(w, p)."""
    x, y, z = np.asarray(w, dtype=float).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def se3_exp(xi: ArrayLike) -> NDArray[np.float64]:
    """The rigid transform exp(xi) of a twist xi = (omega, v) (rotation first), closed form."""
    xi = np.asarray(xi, dtype=float).reshape(6)
    omega, v = xi[:3], xi[3:]
    theta = float(np.linalg.norm(omega))
    W = skew(omega)
    if theta < 1e-9:
        return make_T(np.eye(3) + W, v + 0.5 * W @ v)
    a, b = np.sin(theta) / theta, (1.0 - np.cos(theta)) / theta**2
    c = (1.0 - a) / theta**2
    R = np.eye(3) + a * W + b * (W @ W)
    V = np.eye(3) + b * W + c * (W @ W)
    return make_T(R, V @ v)


def rotation_angle(R: ArrayLike) -> float:
    """Angle (rad) of a rotation matrix; atan2 of sine and cosine keeps full precision near 0."""
    R = np.asarray(R, dtype=float)
    sin = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    cos = 0.5 * (np.trace(R) - 1.0)
    return float(np.arctan2(sin, cos))


def project_points(K: ArrayLike, p_cam: ArrayLike) -> NDArray[np.float64]:
    """Pinhole projection of (N,3) points in an optical frame to (N,2) pixels (OpenCV convention)."""
    p = np.asarray(p_cam, dtype=float).reshape(-1, 3)
    uvw = p @ np.asarray(K, dtype=float).T
    return uvw[:, :2] / uvw[:, 2:3]


def intrinsics_from_fovy(fovy_deg: float, width: int, height: int) -> NDArray[np.float64]:
    """OpenCV camera matrix equal to MuJoCo's pinhole for a camera of vertical FOV `fovy_deg`.

    MuJoCo's OpenGL projection spans the image edges [0, W]; OpenCV puts pixel centres on integers,
    so the principal point is (W-1)/2, (H-1)/2 and the focal length f = (H/2) / tan(fovy/2).
    """
    f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def ray_range_from_depth(depth: NDArray[np.floating], K: ArrayLike) -> NDArray[np.float32]:
    """Range along each pixel's ray from planar (z) depth, for a pinhole camera K."""
    K = np.asarray(K, dtype=float)
    h, w = depth.shape
    x = (np.arange(w, dtype=np.float32) - K[0, 2]) / K[0, 0]
    y = (np.arange(h, dtype=np.float32) - K[1, 2]) / K[1, 1]
    scale = np.sqrt(1.0 + x[None, :] ** 2 + y[:, None] ** 2).astype(np.float32)
    return (depth * scale).astype(np.float32)
