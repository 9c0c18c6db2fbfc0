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

"""The tracker's numpy geometry: projection, sphere fit, silhouette area, poses."""

import math

from katana_sm.core import poses
from katana_sm.vision import geometry
import numpy as np
import pytest

K = np.array([[300.0, 0.0, 160.0], [0.0, 310.0, 118.0], [0.0, 0.0, 1.0]])


def _visible_cap(centre, radius, n=400, rng=None):
    """Points of the sphere's camera-facing cap, as a depth camera samples them."""
    rng = np.random.default_rng(0) if rng is None else rng
    points = []
    while len(points) < n:
        d = rng.normal(size=3)
        p = centre + radius * d / np.linalg.norm(d)
        if (p - centre) @ p < 0:  # the normal faces the camera
            points.append(p)
    return np.array(points)


def test_back_projection_inverts_projection():
    points = np.array([[0.1, -0.2, 1.0], [-0.3, 0.05, 2.5], [0.0, 0.0, 0.7]])
    uv = geometry.project(K, points)
    assert np.allclose(geometry.back_project(K, uv[:, 0], uv[:, 1], points[:, 2]), points)


def test_sphere_fit_recovers_the_centre_from_the_visible_cap():
    centre = np.array([0.12, -0.05, 1.1])
    cap = _visible_cap(centre, 0.03)
    fitted, rms, used = geometry.fit_sphere_known_radius(cap, 0.03)
    assert np.linalg.norm(fitted - centre) < 1e-7 and rms < 1e-7 and used == len(cap)


def test_sphere_fit_drops_outliers_and_tolerates_depth_noise():
    rng = np.random.default_rng(1)
    centre = np.array([-0.2, 0.1, 1.4])
    cap = _visible_cap(centre, 0.03, rng=rng)
    cap *= 1.0 + rng.normal(0.0, 0.002, (len(cap), 1)) / cap[:, 2:3]  # 2 mm along the rays
    background = cap[:20] * 1.5  # depth from behind the rim
    fitted, _, used = geometry.fit_sphere_known_radius(np.vstack([cap, background]), 0.03,
                                                       outlier_m=0.015)
    assert used == len(cap)
    assert np.linalg.norm(fitted - centre) < 1e-3


def test_silhouette_area_matches_a_pixel_count():
    for centre in ([0.0, 0.0, 1.0], [0.35, -0.2, 0.8], [-0.5, 0.4, 1.5]):
        centre = np.asarray(centre)
        radius = 0.05
        # Count a fine sub-pixel grid of rays that meet the sphere.
        uv = geometry.project(K, centre[None])[0]
        half = 2.5 * K[0, 0] * radius / (centre[2] - radius)
        step = 0.1
        us, vs = np.meshgrid(np.arange(uv[0] - half, uv[0] + half, step),
                             np.arange(uv[1] - half, uv[1] + half, step))
        rays = geometry.back_project(K, us.ravel(), vs.ravel(), np.ones(us.size))
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        along = rays @ centre
        hit = centre @ centre - along ** 2 < radius ** 2
        counted = hit.sum() * step * step
        assert geometry.sphere_silhouette_area_px(K, centre, radius) == pytest.approx(
            counted, rel=0.01)


def test_quaternion_and_matrix_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        pose = poses.pose_from_position_quaternion([1.0, 2.0, 3.0], q)
        back = poses.quaternion_from_rotation(pose[:3, :3])
        assert np.allclose(back, q) or np.allclose(back, -q)
        assert np.allclose(poses.check_pose(pose)[:3, 3], [1.0, 2.0, 3.0])


def test_bad_camera_matrix_and_pose_are_rejected_by_name():
    with pytest.raises(ValueError, match='camera matrix K must be 3x3'):
        geometry.check_camera_matrix(np.eye(4))
    with pytest.raises(ValueError, match='positive focal'):
        geometry.check_camera_matrix(np.zeros(9))
    with pytest.raises(ValueError, match='not orthonormal'):
        poses.check_pose(np.diag([2.0, 1.0, 1.0, 1.0]))
    assert math.isnan(geometry.sphere_silhouette_area_px(K, [0.0, 0.0, 0.01], 0.05))
