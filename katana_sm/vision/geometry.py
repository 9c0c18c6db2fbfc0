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
Pinhole geometry for the tracker, in numpy: back-projection, sphere fitting.

Rigid poses (4x4 transforms, quaternions) are :mod:`katana_sm.core.poses`, below
both the tracker and the simulator.

Pixel coordinates follow ``sensor_msgs/CameraInfo``: integer values are pixel
centres and ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``; the optical frame
has z forward, x right, y down.
"""

import math

import numpy as np


def check_camera_matrix(K):
    """Return ``K`` as a (3, 3) float array, or raise naming what is wrong."""
    K = np.asarray(K, dtype=float)
    if K.shape == (9,):
        K = K.reshape(3, 3)
    if K.shape != (3, 3):
        raise ValueError(f'camera matrix K must be 3x3 (or 9 values), got shape {K.shape}')
    if not (K[0, 0] > 0 and K[1, 1] > 0 and np.all(np.isfinite(K))):
        raise ValueError(f'camera matrix K needs positive focal lengths, got {K.tolist()}')
    return K


def project(K, points):
    """Return the pixel coordinates (n, 2) of optical-frame points (n, 3)."""
    points = np.atleast_2d(points)
    uvw = points @ np.asarray(K, dtype=float).T
    return uvw[:, :2] / uvw[:, 2:3]


def back_project(K, u, v, depth):
    """
    Return the optical-frame points (n, 3) of pixels ``(u, v)`` at ``depth`` (m along z).

    :param K: (3, 3) camera matrix.
    :param u: column coordinates (n,).
    :param v: row coordinates (n,).
    :param depth: depth along the optical axis (n,).
    """
    depth = np.asarray(depth, dtype=float)
    x = (np.asarray(u, dtype=float) - K[0, 2]) * depth / K[0, 0]
    y = (np.asarray(v, dtype=float) - K[1, 2]) * depth / K[1, 1]
    return np.stack([x, y, depth], axis=-1)


def sphere_silhouette_area_px(K, centre, radius):
    """
    Return the area (pixels) of the image of a sphere of ``radius`` at ``centre``.

    The silhouette of a sphere seen at distance ``D`` is a cone of half-angle
    ``beta = asin(R / D)``; cut by the image plane at angle ``alpha`` from the
    optical axis it is an ellipse of area
    ``pi sin^2(beta) cos(beta) / (cos^2(alpha) - sin^2(beta))^(3/2)`` (in units
    of the normalised image plane), times ``fx fy`` in pixels.

    :param K: (3, 3) camera matrix.
    :param centre: optical-frame centre (3,), metres.
    :param radius: sphere radius (m).
    :return: the area, or ``nan`` if the camera is inside the sphere or the
        silhouette is not a bounded ellipse.
    """
    centre = np.asarray(centre, dtype=float)
    distance = float(np.linalg.norm(centre))
    if distance <= radius:
        return math.nan
    sin_b = radius / distance
    cos_b = math.sqrt(1.0 - sin_b * sin_b)
    cos_a = centre[2] / distance
    denominator = cos_a * cos_a - sin_b * sin_b
    if denominator <= 0:
        return math.nan
    return K[0, 0] * K[1, 1] * math.pi * sin_b * sin_b * cos_b / denominator ** 1.5


def fit_sphere_known_radius(points, radius, start=None, iterations=4, outlier_m=None):
    """
    Least-squares centre of a sphere of known ``radius`` through surface ``points``.

    Gauss-Newton on ``sum (|p_i - c| - R)^2``. A camera sees only the near cap
    of the sphere; the known radius is what fixes the depth of the centre.
    The default start uses that pixels sample the visible cap uniformly in
    image area, so their mean lies ``2 R / 3`` in front of the centre (the
    coordinate-wise median replaces the mean when outliers are expected).

    :param points: (n, 3) surface points in a frame whose origin is the
        camera's centre (the optical frame).
    :param radius: the sphere's radius (m).
    :param start: initial centre (3,); default from the points' mean as above.
    :param iterations: at most this many Gauss-Newton steps (it stops when a
        step is below 1e-6 m).
    :param outlier_m: before each of the first two steps, drop points whose
        residual exceeds this (m), e.g. depth from the background at the blob's
        rim; ``None`` keeps all.
    :return: ``(centre (3,), rms residual (m), points used)``.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 3:
        raise ValueError(f'need at least 3 points of shape (n, 3), got {points.shape}')
    if start is None:
        mean = points.mean(axis=0) if outlier_m is None else np.median(points, axis=0)
        start = mean * (1.0 + 2.0 * radius / (3.0 * math.sqrt(float(mean @ mean))))
    centre = np.array(start, dtype=float)
    for iteration in range(iterations + 1):
        offset = points - centre
        distance = np.sqrt(np.einsum('ij,ij->i', offset, offset))
        np.maximum(distance, 1e-12, out=distance)
        residual = distance - radius
        if outlier_m is not None and iteration < 2:
            keep = np.abs(residual) <= outlier_m
            if 3 <= np.count_nonzero(keep) < len(keep):
                points, offset, distance, residual = (points[keep], offset[keep],
                                                      distance[keep], residual[keep])
        if iteration == iterations:
            break
        # Jacobian rows are -(p - c) / |p - c| = -u: solve (U^T U) s = U^T r.
        unit = offset / distance[:, None]
        step = _solve_symmetric3(unit.T @ unit, unit.T @ residual)
        centre += step
        if step @ step < 1e-12:  # converged to 1 micrometre
            offset = points - centre
            residual = np.sqrt(np.einsum('ij,ij->i', offset, offset)) - radius
            break
    rms = math.sqrt(float(residual @ residual) / len(residual))
    return centre, rms, len(residual)


def _solve_symmetric3(a, b):
    """Solve the 3x3 symmetric system ``a s = b`` by Cramer's rule (0 if singular)."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = a.tolist()
    b0, b1, b2 = b.tolist()
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    if abs(det) < 1e-300:
        return np.zeros(3)
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    return np.array([c00 * b0 + c01 * b1 + c02 * b2, c01 * b0 + c11 * b1 + c12 * b2,
                     c02 * b0 + c12 * b1 + c22 * b2]) / det
