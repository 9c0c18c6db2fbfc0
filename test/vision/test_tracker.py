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

"""The colour-sphere tracker on frames rendered by the pybullet world."""

import cv2
from katana_sm.sim.world import PybulletKatana
from katana_sm.vision.draw import draw_detections, save_detection_figure
from katana_sm.vision.evaluation import evaluate_accuracy, summarize, tracker_for
from katana_sm.vision.tracker import SphereTarget, SphereTracker
import numpy as np
import pytest


@pytest.fixture(scope='module')
def world():
    with PybulletKatana() as w:
        yield w


def _scene(world, q=(0.3, 0.6, 0.4, 0.2), ball=(0.35, -0.25, 0.25)):
    world.reset(q)
    world.place_ball(ball)
    return world.render(segmentation=True)


@pytest.mark.parametrize('kwargs', [{}, {'depth_noise_m': 0.002, 'depth_encoding': '16UC1'}])
def test_tracker_error_on_rendered_frames_is_within_the_targets(kwargs):
    # 40 random reachable scenes at 320x240; the benchmark runs 120.
    summary = summarize(evaluate_accuracy(40, seed=11, **kwargs))
    for name, stats in summary.items():
        assert stats['seen'] >= 12, name
        assert stats['missed'] == 0, name
        assert stats['median_m'] <= 0.002, name
        assert stats['p90_m'] <= 0.005, name
        assert stats['accepted_occluded'] == 0, name


def test_objects_out_of_view_are_not_returned(world):
    world.reset([np.pi / 2 + 0.8, 0.5, 0.0, 0.0])
    inverse = np.linalg.inv(world.camera_pose)
    assert (inverse[:3, :3] @ world.tcp_position() + inverse[:3, 3])[2] > 0
    world.place_ball(world.camera_pose[:3, 3] - 0.3 * world.camera_pose[:3, 2])  # behind it
    rgb, depth = world.render()
    detections = tracker_for(world).track(rgb, depth)
    assert detections['target'].reason == 'not_found'
    assert detections['target'].position is None and not detections['target'].seen


def test_ball_cut_by_the_image_border_is_not_returned(world):
    pose, K = world.camera_pose, world.K
    ray = np.linalg.inv(K) @ np.array([0.0, 120.0, 1.0])  # through the left edge
    world.reset([0.0, 2.0, 0.0, 0.0])
    world.place_ball(pose[:3, :3] @ (ray * 0.9) + pose[:3, 3])
    rgb, depth = world.render()
    detection = tracker_for(world).track(rgb, depth)['target']
    assert detection.reason == 'at_border' and detection.position is None


def _occlusion_sweep(world, which, occluder_point, behind_m, offsets):
    """Slide ``which`` sideways behind ``occluder_point`` (as the camera sees it)."""
    pose = world.camera_pose
    eye, right = pose[:3, 3], pose[:3, 0]
    ray = (occluder_point - eye) / np.linalg.norm(occluder_point - eye)
    rows = []
    for offset in offsets:
        position = occluder_point + behind_m * ray + offset * right
        if which == 'target':
            world.place_ball(position)
            truth = position
        else:
            # The ball hides the hand marker: put it between the camera and the TCP.
            truth = world.tcp_position()
            world.place_ball(truth - behind_m * ray + offset * right)
        rgb, depth, seg = world.render(segmentation=True)
        detection = tracker_for(world).track(rgb, depth)[which]
        rows.append((world.visible_fraction(seg, which), detection, truth))
    return rows


@pytest.mark.parametrize('which', ['target', 'hand'])
def test_partly_hidden_spheres_are_not_returned_and_whole_ones_are(world, which):
    if which == 'target':
        # The ball slides out from behind the arm's pan column.
        world.reset([0.0, 2.0, 0.0, 0.0])
        rows = _occlusion_sweep(world, 'target', np.array([0.0, 0.0, 0.15]), 0.15,
                                np.linspace(0.0, 0.2, 21))
    else:
        # The ball slides off the line of sight to the hand marker.
        world.reset([0.4, 0.6, 0.2, 0.0])
        rows = _occlusion_sweep(world, 'hand', world.tcp_position(), 0.25,
                                np.linspace(0.0, 0.09, 19))
    partly = [d for v, d, _ in rows if 0.05 < v < 0.7]
    whole = [(d, t) for v, d, t in rows if v >= 0.99]
    assert len(partly) >= 2 and len(whole) >= 2
    assert all(not d.seen and d.position is None for d in partly)
    assert all(d.reason == 'occluded' for d in partly if d.pixel is not None)
    assert all(d.seen and np.linalg.norm(d.position - t) < 0.002 for d, t in whole)
    # Whatever is returned in between is still accurate.
    assert all(np.linalg.norm(d.position - t) < 0.005 for _, d, t in rows if d.seen)


def test_other_camera_encodings_give_the_same_positions(world):
    rgb, depth, _ = _scene(world)
    reference = tracker_for(world).track(rgb, depth)
    millimetres = np.where(np.isfinite(depth), np.round(depth * 1000.0), 0).astype(np.uint16)
    other = tracker_for(world).track(np.ascontiguousarray(rgb[:, :, ::-1]), millimetres,
                                     encoding='bgr8')
    for name in ('hand', 'target'):
        assert reference[name].seen and other[name].seen
        assert np.linalg.norm(reference[name].position - other[name].position) < 0.001


def test_tracking_windows_give_the_same_result_as_whole_frame_search(world):
    world.reset([0.3, 0.6, 0.4, 0.2])
    world.place_ball([0.35, -0.25, 0.25])
    rng = np.random.default_rng(5)
    windowed, whole = tracker_for(world), tracker_for(world, use_roi=False)
    seen = 0
    for _ in range(15):
        world.set_joint_velocities(rng.uniform(-1.0, 1.0, 4))
        world.advance(1.0 / 30.0)
        rgb, depth = world.render()
        a, b = windowed.track(rgb, depth), whole.track(rgb, depth)
        for name in a:
            assert a[name].reason == b[name].reason
            if a[name].seen:
                seen += 1
                assert np.allclose(a[name].position, b[name].position, atol=1e-9)
    assert seen >= 20


def test_a_wrong_radius_makes_the_blob_too_large_and_unreturned(world):
    rgb, depth, _ = _scene(world)
    target = SphereTarget('target', world.ball_radius / 2, (5, 110, 50), (22, 255, 255))
    tracker = SphereTracker([target], camera_pose=world.camera_pose, camera_matrix=world.K)
    detection = tracker.track(rgb, depth)['target']
    assert detection.reason in ('too_large', 'bad_fit') and detection.position is None


def test_a_red_hue_range_wraps_through_zero():
    with PybulletKatana(ball_rgba=(0.9, 0.05, 0.12, 1.0)) as red:
        red.reset([0.0, 2.0, 0.0, 0.0])
        red.place_ball([0.3, 0.2, 0.3])
        rgb, depth = red.render()
        target = SphereTarget.from_rgb('target', red.ball_radius, (0.9, 0.05, 0.12))
        assert target.hsv_low[0] > target.hsv_high[0]
        tracker = SphereTracker([target], camera_pose=red.camera_pose, camera_matrix=red.K)
        detection = tracker.track(rgb, depth)['target']
        assert detection.seen
        assert np.linalg.norm(detection.position - [0.3, 0.2, 0.3]) < 0.002


def test_bad_inputs_are_rejected_naming_what_is_wrong(world):
    rgb, depth, _ = _scene(world)
    tracker = tracker_for(world)
    with pytest.raises(ValueError, match='encoding'):
        tracker.track(rgb, depth, encoding='mono8')
    with pytest.raises(ValueError, match='registered'):
        tracker.track(rgb, depth[:-1])
    with pytest.raises(ValueError, match='no camera matrix'):
        SphereTracker().track(rgb, depth)
    with pytest.raises(ValueError, match='radius_m'):
        SphereTarget('x', -1.0, (0, 0, 0), (10, 255, 255))
    with pytest.raises(ValueError, match='distinct names'):
        SphereTracker([SphereTarget('x', 0.02, (0, 0, 0), (9, 9, 9))] * 2)


def test_drawn_detections_mark_both_spheres(world, tmp_path):
    rgb, depth, _ = _scene(world)
    detections = tracker_for(world).track(rgb, depth)
    drawn = draw_detections(rgb, detections, scale=2)
    assert drawn.shape == (480, 640, 3)
    assert np.abs(drawn.astype(int) - cv2.resize(rgb, (640, 480),
                                                 interpolation=cv2.INTER_NEAREST)).sum() > 0
    result = save_detection_figure(tmp_path / 'detections.png')
    image = cv2.imread(str(tmp_path / 'detections.png'))
    assert image.shape == (480, 640, 3)
    assert all(d.seen and np.linalg.norm(d.position - t) < 0.002 for d, t in result.values())
    result = save_detection_figure(tmp_path / 'rejected.png', want='rejected')
    assert any(not d.seen and d.position is None for d, _ in result.values())
    assert (tmp_path / 'rejected.png').stat().st_size > 1000
