"""4x4 view and projection matrices, float64, OpenGL clip conventions.

Matrices act on column vectors (``clip = P @ V @ world``); they are sent to
GLSL transposed, because numpy stores rows and GLSL reads columns.
"""

import numpy as np


def normalize(v):
    """Unit vectors along the last axis (float64)."""
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def perpendicular_basis(directions):
    """Two unit vectors (N, 3) each, perpendicular to ``directions`` and to each other."""
    d = normalize(directions)
    helper = np.where(np.abs(d[:, 1:2]) > 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = normalize(np.cross(d, helper))
    return e1, np.cross(d, e1)


def look_at(eye, target, up):
    """Right-handed view matrix: the eye at the origin looking down -z, +y up."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = normalize(np.asarray(target, dtype=np.float64) - eye)
    right = normalize(np.cross(forward, up))
    true_up = np.cross(right, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def any_up(direction):
    """An up vector that is not parallel to ``direction``."""
    direction = normalize(direction)
    return np.array([1.0, 0.0, 0.0]) if abs(direction[1]) > 0.9 else np.array([0.0, 1.0, 0.0])


def perspective(fov_y_deg, aspect, near, far):
    """OpenGL perspective projection; ``far=inf`` gives the infinite far plane."""
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = f / aspect, f
    proj[3, 2] = -1.0
    if np.isinf(far):
        proj[2, 2], proj[2, 3] = -1.0, -2.0 * near
    else:
        proj[2, 2] = (far + near) / (near - far)
        proj[2, 3] = 2.0 * far * near / (near - far)
    return proj


def orthographic(left, right, bottom, top, near, far):
    """OpenGL orthographic projection of the view-space box [l,r]x[b,t]x[-far,-near]."""
    proj = np.eye(4)
    proj[0, 0] = 2.0 / (right - left)
    proj[1, 1] = 2.0 / (top - bottom)
    proj[2, 2] = -2.0 / (far - near)
    proj[0, 3] = -(right + left) / (right - left)
    proj[1, 3] = -(top + bottom) / (top - bottom)
    proj[2, 3] = -(far + near) / (far - near)
    return proj


def transform_points(matrix, points):
    """Apply a 4x4 affine matrix to (..., 3) points (no perspective divide)."""
    points = np.asarray(points, dtype=np.float64)
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def gl_matrix(matrix):
    """Bytes of a float64 numpy matrix in the column-major float32 layout GLSL reads."""
    return np.ascontiguousarray(matrix.T, dtype=np.float32).tobytes()
