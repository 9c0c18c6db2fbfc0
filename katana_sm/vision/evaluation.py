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
The tracker's accuracy against pybullet's ground truth, on rendered frames.

Each trial puts the simulated arm at a random posture whose TCP is above the
floor, the ball at the TCP of another such posture (so it is reachable),
renders one RGB-D frame and runs a fresh tracker on it. The ground-truth
visible share of each sphere comes from the renderer's segmentation mask.
"""

import math

from katana_sm.sim.camera import Intrinsics
from katana_sm.vision.tracker import DEFAULT_TARGETS, SphereTarget, SphereTracker
import numpy as np


def random_reachable_posture(world, rng, min_height=0.05):
    """Return a uniform random posture (4,) whose TCP is at least ``min_height`` up."""
    for _ in range(10000):
        q = rng.uniform(world.joint_lower, world.joint_upper)
        world.reset(q)
        if world.tcp_position()[2] >= min_height:
            return q
    raise RuntimeError('no posture found above min_height')  # pragma: no cover


def tracker_for(world, **kwargs):
    """Return a :class:`SphereTracker` set up for ``world``'s camera and spheres."""
    radii = {'hand': world.marker_radius, 'target': world.ball_radius}
    targets = [SphereTarget(t.name, radii[t.name], t.hsv_low, t.hsv_high)
               for t in DEFAULT_TARGETS]
    return SphereTracker(targets, camera_pose=world.camera_pose, camera_matrix=world.K,
                         **kwargs)


def evaluate_accuracy(n_trials=40, seed=0, width=320, height=240, tool_length=0.0,
                      depth_noise_m=0.0, depth_encoding='32FC1', world=None):
    """
    Run ``n_trials`` rendered trials and return one record per object and trial.

    :param n_trials: random scenes.
    :param seed: seed of the scenes' generator.
    :param width: image width (pixels); the field of view stays 60 degrees.
    :param height: image height (pixels).
    :param tool_length: tool on the arm (m).
    :param depth_noise_m: standard deviation of Gaussian noise added to each
        depth pixel (m), drawn from a generator seeded with ``(seed, 1)``.
    :param depth_encoding: ``32FC1`` (float metres) or ``16UC1`` (uint16 mm,
        as many depth cameras publish).
    :param world: an existing :class:`~katana_sm.sim.world.PybulletKatana` to use.
    :return: list of dicts with ``trial``, ``object``, ``visible`` (ground
        truth share), ``reason``, ``seen``, ``error_m`` (nan if not seen),
        ``area_ratio``.
    """
    from katana_sm.sim.world import PybulletKatana
    if depth_encoding not in ('32FC1', '16UC1'):
        raise ValueError(f"depth_encoding must be '32FC1' or '16UC1', got {depth_encoding!r}")
    own = world is None
    if own:
        world = PybulletKatana(tool_length=tool_length,
                               intrinsics=Intrinsics.from_fov(width, height, 60.0))
    rng = np.random.default_rng(seed)
    noise = np.random.default_rng([seed, 1])
    records = []
    try:
        for trial in range(n_trials):
            random_reachable_posture(world, rng)
            q_hand = world.joint_positions()
            random_reachable_posture(world, rng, min_height=world.ball_radius + 0.02)
            world.place_ball(world.tcp_position())
            world.reset(q_hand)
            rgb, depth, seg = world.render(segmentation=True)
            if depth_noise_m > 0:
                depth = depth + noise.normal(0.0, depth_noise_m, depth.shape).astype(np.float32)
            if depth_encoding == '16UC1':
                finite = np.isfinite(depth)
                depth = np.where(finite, np.round(1000.0 * np.where(finite, depth, 0.0)),
                                 0).clip(0, 65535).astype(np.uint16)
            detections = tracker_for(world).track(rgb, depth)
            truth = {'hand': world.tcp_position(), 'target': world.ball_position()}
            for name, detection in detections.items():
                error = math.nan if not detection.seen else float(
                    np.linalg.norm(detection.position - truth[name]))
                records.append({'trial': trial, 'object': name,
                                'visible': world.visible_fraction(seg, name),
                                'reason': detection.reason, 'seen': detection.seen,
                                'error_m': error, 'area_ratio': detection.area_ratio})
    finally:
        if own:
            world.close()
    return records


def summarize(records, min_visible=0.99):
    """
    Summarise records per object: errors over the seen, wholly visible ones.

    :param records: from :func:`evaluate_accuracy`.
    :param min_visible: ground-truth visible share above which an object counts
        as unoccluded.
    :return: ``{object: dict}`` with ``trials``, ``returned`` (positions
        returned, occluded or not), ``unoccluded``, ``seen``
        (unoccluded and returned), ``median_m``, ``p90_m``, ``max_m``,
        ``missed`` (unoccluded but not returned), ``accepted_occluded``
        (returned although less than 70 % visible) and its worst error.
    """
    out = {}
    for name in sorted({r['object'] for r in records}):
        rows = [r for r in records if r['object'] == name]
        clear = [r for r in rows if r['visible'] >= min_visible]
        errors = np.array([r['error_m'] for r in clear if r['seen']])
        hidden_seen = [r for r in rows if r['visible'] < 0.7 and r['seen']]
        out[name] = {
            'trials': len(rows), 'returned': sum(r['seen'] for r in rows),
            'unoccluded': len(clear), 'seen': len(errors),
            'median_m': float(np.median(errors)) if len(errors) else math.nan,
            'p90_m': float(np.percentile(errors, 90)) if len(errors) else math.nan,
            'max_m': float(errors.max()) if len(errors) else math.nan,
            'missed': len(clear) - len(errors),
            'accepted_occluded': len(hidden_seen),
            'accepted_occluded_max_m': max((r['error_m'] for r in hidden_seen),
                                           default=math.nan)}
    return out
