# Copyright 2026 The katana_sm authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
A pinhole RGB-D camera model and its OpenGL matrices, in numpy.

Conventions are ROS's: the optical frame has z forward, x right, y down; ``K``
maps a point of the optical frame to pixel coordinates where integer values
are pixel centres (``sensor_msgs/CameraInfo``). The OpenGL matrices given to
pybullet are built so that its images obey that ``K``.
"""

import dataclasses
import math

import numpy as np

# pybullet's TinyRenderer samples each pixel at the integer window coordinate
# (its lower-left corner) instead of its centre. With the image's rows counted
# from the top, a point the textbook projection puts at (u, v) is drawn at
# (u + 0.5, v - 0.5): half a column right and half a row up, so a principal
# point taken at face value is one row off between the two axes' conventions.
# Measured from the centroids of rendered spheres and from back-projecting the
# rendered floor (test/sim/test_camera.py checks both); the projection matrix below
# compensates, so images obey the published K exactly.
TINY_RENDERER_ROW_OFFSET_PX = -0.5
TINY_RENDERER_COL_OFFSET_PX = 0.5


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """
    Return the 4x4 pose of an optical frame at ``eye`` looking at ``target``.

    :param eye: camera position (3,) in the parent (base) frame, metres.
    :param target: a point (3,) the optical axis passes through.
    :param up: a direction that appears upward in the image (not parallel to the view).
    :return: ``T_parent_optical`` (4, 4): columns are the optical x (right),
        y (down), z (forward) axes and the position.
    """
    eye = np.asarray(eye, dtype=float)
    forward = np.asarray(target, dtype=float) - eye
    norm = np.linalg.norm(forward)
    if not norm > 1e-9:
        raise ValueError('look_at: target must differ from eye')
    forward /= norm
    right = np.cross(forward, np.asarray(up, dtype=float))
    if np.linalg.norm(right) < 1e-9:
        raise ValueError('look_at: up must not be parallel to the viewing direction')
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, eye
    return pose


@dataclasses.dataclass(frozen=True)
class Intrinsics:
    """
    Pinhole intrinsics of a ``width`` x ``height`` image (pixels).

    ``fx``, ``fy`` focal lengths and ``cx``, ``cy`` principal point, in pixels,
    with integer coordinates at pixel centres (ROS ``CameraInfo.k``).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self):
        for name in ('width', 'height'):
            value = getattr(self, name)
            if not (isinstance(value, (int, np.integer)) and 8 <= value <= 8192):
                raise ValueError(f'camera {name} must be an integer in [8, 8192], got {value!r}')
        for name in ('fx', 'fy'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'camera {name} must be a positive number, got {value!r}')
        for name in ('cx', 'cy'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'camera {name} must be finite')

    @classmethod
    def from_fov(cls, width, height, vertical_fov_deg):
        """Square pixels, centred principal point, vertical field of view in degrees."""
        if not 1.0 <= vertical_fov_deg <= 170.0:
            raise ValueError(f'vertical_fov_deg must be in [1, 170], got {vertical_fov_deg!r}')
        f = 0.5 * height / math.tan(math.radians(vertical_fov_deg) / 2.0)
        return cls(int(width), int(height), f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def K(self):  # noqa: N802 (the conventional name)
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width, height):
        """Return the same field of view at another resolution."""
        sx, sy = width / self.width, height / self.height
        return Intrinsics(int(width), int(height), self.fx * sx, self.fy * sy,
                          (self.cx + 0.5) * sx - 0.5, (self.cy + 0.5) * sy - 0.5)


def opengl_projection(intrinsics, near, far, row_offset=TINY_RENDERER_ROW_OFFSET_PX,
                      col_offset=TINY_RENDERER_COL_OFFSET_PX):
    """
    Return the OpenGL projection matrix (4, 4) whose images obey ``intrinsics``.

    :param intrinsics: :class:`Intrinsics`.
    :param near: near clipping distance (m), > 0.
    :param far: far clipping distance (m), > near.
    :param row_offset: rows by which the renderer shifts the image down
        (compensated here).
    :param col_offset: columns by which it shifts the image right.
    :return: the matrix, row-major (pybullet wants ``matrix.T.ravel()``).
    """
    if not 0 < near < far:
        raise ValueError(f'need 0 < near < far, got near={near!r}, far={far!r}')
    w, h = intrinsics.width, intrinsics.height
    cx = intrinsics.cx + 0.5 - col_offset
    cy = intrinsics.cy + 0.5 - row_offset
    return np.array([
        [2.0 * intrinsics.fx / w, 0.0, 1.0 - 2.0 * cx / w, 0.0],
        [0.0, 2.0 * intrinsics.fy / h, 2.0 * cy / h - 1.0, 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2.0 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0]])


def opengl_view(pose):
    """Return the OpenGL view matrix (4, 4) of an optical frame pose ``T_world_optical``."""
    pose = np.asarray(pose, dtype=float)
    gl_from_optical = np.diag([1.0, -1.0, -1.0, 1.0])
    return gl_from_optical @ np.linalg.inv(pose)


def depth_from_buffer(buffer, near, far):
    """
    Convert an OpenGL depth buffer (values in [0, 1]) to depth along the optical axis (m).

    Pixels at the far plane (nothing rendered) become ``inf``.
    """
    buffer = np.asarray(buffer, dtype=np.float64)
    depth = far * near / (far - (far - near) * buffer)
    depth[buffer >= 1.0] = np.inf
    return depth.astype(np.float32)
