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

"""Rendered images obey the published K; depth is metres along the optical axis."""

from katana_sm.sim import camera, world as world_module
from katana_sm.sim.camera import Intrinsics, look_at
from katana_sm.sim.world import PybulletKatana
import numpy as np
import pytest


def _centroid_offsets(world, rng, count=25, min_visible=0.999):
    """Mean (u, v) of rendered ball centroids minus where K projects the centre."""
    inverse = np.linalg.inv(world.camera_pose)
    offsets = []
    for _ in range(count):
        p = rng.uniform([-0.5, -0.5, 0.05], [0.6, 0.6, 0.7])
        world.place_ball(p)
        _, _, seg = world.render(segmentation=True)
        mask = seg == world.ball_segment_id
        if world.visible_fraction(seg, 'target') < min_visible:
            continue
        c = inverse[:3, :3] @ p + inverse[:3, 3]
        uv = world.K @ c
        vs, us = np.nonzero(mask)
        offsets.append([us.mean() - uv[0] / uv[2], vs.mean() - uv[1] / uv[2]])
    assert len(offsets) >= 10
    return np.mean(offsets, axis=0)


@pytest.mark.parametrize('intrinsics', [Intrinsics.from_fov(320, 240, 60.0),
                                        Intrinsics(200, 150, 160.0, 150.0, 90.3, 80.8)])
def test_rendered_spheres_land_where_k_projects_them(intrinsics):
    with PybulletKatana(intrinsics=intrinsics) as w:
        w.reset([0.0, 2.0, 0.0, 0.0])
        offset = _centroid_offsets(w, np.random.default_rng(0))
    assert np.all(np.abs(offset) < 0.08), offset


def test_uncompensated_tiny_renderer_is_half_a_pixel_off_on_each_axis(monkeypatch):
    # The trap the compensation handles: with the textbook projection the scene
    # is drawn half a column right and half a row up of where K puts it.
    textbook = camera.opengl_projection
    monkeypatch.setattr(world_module, 'opengl_projection',
                        lambda i, near, far: textbook(i, near, far, 0.0, 0.0))
    with PybulletKatana() as w:
        w.reset([0.0, 2.0, 0.0, 0.0])
        # (The shifted image no longer matches K's disc exactly: looser visibility.)
        offset = _centroid_offsets(w, np.random.default_rng(0), min_visible=0.8)
    assert offset == pytest.approx([0.5, -0.5], abs=0.08)


def test_depth_back_projects_the_floor_onto_z_zero():
    # A rolled camera with an off-centre principal point, so both image axes
    # and both principal-point coordinates matter.
    pose = look_at((0.9, -0.6, 0.8), (0.1, 0.1, 0.0), up=(0.3, 0.0, 1.0))
    intrinsics = Intrinsics(160, 120, 120.0, 125.0, 70.2, 64.9)
    with PybulletKatana(camera_pose=pose, intrinsics=intrinsics) as w:
        w.reset([0.0, 2.0, 0.0, 0.0])
        _, depth, seg = w.render(segmentation=True)
        floor = (seg == w.floor) & np.isfinite(depth)
        vs, us = np.nonzero(floor)
        z = depth[vs, us].astype(float)
        K = w.K
        points = np.stack([(us - K[0, 2]) * z / K[0, 0], (vs - K[1, 2]) * z / K[1, 1], z], 1)
        world_points = points @ pose[:3, :3].T + pose[:3, 3]
    assert floor.sum() > 5000
    assert np.max(np.abs(world_points[:, 2])) < 1e-3
    assert np.isinf(depth[seg == -1]).all() and np.isfinite(depth[seg >= 0]).all()


def test_camera_info_describes_the_rendered_images(tmp_path):
    intrinsics = Intrinsics(160, 120, 120.0, 125.0, 70.2, 64.9)
    with PybulletKatana(intrinsics=intrinsics) as w:
        info = w.camera_info()
        rgb, depth = w.render()
    assert (info['width'], info['height']) == (160, 120)
    assert info['k'] == [120.0, 0.0, 70.2, 0.0, 125.0, 64.9, 0.0, 0.0, 1.0]
    assert info['p'][:3] == [120.0, 0.0, 70.2] and info['p'][3] == 0.0
    assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
    assert depth.shape == (120, 160) and depth.dtype == np.float32


def test_depth_buffer_conversion_inverts_the_perspective_mapping():
    near, far = 0.1, 6.0
    z = np.array([0.1, 0.5, 1.3, 5.9])
    buffer = (far + near) / (far - near) / 2 + 0.5 - far * near / (far - near) / z
    assert np.allclose(camera.depth_from_buffer(buffer, near, far), z, rtol=1e-6)
    assert np.isinf(camera.depth_from_buffer(np.array([1.0]), near, far)).all()


def test_look_at_gives_a_right_handed_optical_frame():
    pose = look_at((1.0, -1.0, 1.0), (0.0, 0.0, 0.0))
    rotation = pose[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3))
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    assert np.allclose(rotation[:, 2], -np.array([1.0, -1.0, 1.0]) / np.sqrt(3))
    assert rotation[2, 1] < 0  # image "down" points down in the world
    with pytest.raises(ValueError, match='up must not be parallel'):
        look_at((0, 0, 1), (0, 0, 0))


def test_bad_intrinsics_are_rejected_by_name():
    with pytest.raises(ValueError, match='fx'):
        Intrinsics(320, 240, -1.0, 100.0, 160.0, 120.0)
    with pytest.raises(ValueError, match='width'):
        Intrinsics(3, 240, 100.0, 100.0, 1.0, 120.0)
