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
Physics, rendering and tracking speed, and the tracker's accuracy.

Rows: physics steps per second (our clamped, servoed step beside a bare
``stepSimulation``); TinyRenderer ms per frame; tracker ms per frame at
320x240 and 640x480, while tracking (windows around the last blobs) and cold
(whole-frame search every frame), beside a plain ``cv2.cvtColor`` +
``cv2.inRange`` + ``cv2.moments`` per target on the whole frame (which gives
2D centroids only); and the 3D error over random reachable scenes.
"""

import time

from katana_sm.sim.camera import Intrinsics
from katana_sm.sim.world import PybulletKatana
from katana_sm.vision.evaluation import evaluate_accuracy, summarize, tracker_for
from katana_sm.vision.tracker import DEFAULT_TARGETS
import numpy as np


def _per_call(function, repeat, rounds=5):
    """
    Return the best over ``rounds`` of the mean time (s) of ``repeat`` calls.

    The best round is the one least disturbed by other work on a shared machine.
    """
    function()
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeat):
            function()
        times.append((time.perf_counter() - start) / repeat)
    return float(np.min(times))


def _row(case, value, unit, baseline=None, target=None):
    return {'benchmark': 'vision', 'case': case, 'value': value, 'unit': unit,
            'baseline': baseline, 'target': target}


def _frames(world, count, seed):
    """Render ``count`` frames of the arm sweeping, the ball still."""
    rng = np.random.default_rng(seed)
    world.reset([0.3, 0.6, 0.4, 0.2])
    world.place_ball([0.35, -0.25, 0.25])
    frames = []
    for _ in range(count):
        world.set_joint_velocities(rng.uniform(-0.8, 0.8, 4))
        world.advance(1.0 / 30.0)
        frames.append(world.render())
    return frames


def _baseline(frames):
    import cv2
    index = [0]

    def run():
        rgb = frames[index[0] % len(frames)][0]
        index[0] += 1
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        for target in DEFAULT_TARGETS:
            cv2.moments(cv2.inRange(hsv, target.hsv_low, target.hsv_high), True)
    return run


def _tracking(tracker, frames, cold):
    index = [0]

    def run():
        rgb, depth = frames[index[0] % len(frames)]
        index[0] += 1
        if cold:
            tracker.reset()
        tracker.track(rgb, depth)
    return run


def run(quick=False):
    rows = []
    with PybulletKatana() as world:
        world.reset([0.0, 0.5, 0.3, 0.2])
        world.set_joint_velocities([0.5, 0.3, -0.3, 0.2])
        steps = 300 if quick else 3000
        ours = _per_call(lambda: world.step(), steps, 3)
        bare = _per_call(world.client.stepSimulation, steps, 3)
        rows.append(_row('physics step (clamped servo + stepSimulation), dt 1/240 s',
                         1.0 / ours, 'steps/s', 1.0 / bare))

    for width, height, target in ((320, 240, '<= 1'), (640, 480, '<= 3')):
        with PybulletKatana(intrinsics=Intrinsics.from_fov(width, height, 60.0)) as world:
            render = _per_call(world.render, 3 if quick else 10, 3)
            rows.append(_row(f'render {width}x{height} (TinyRenderer, rgb + depth)',
                             1000.0 * render, 'ms/frame'))
            frames = _frames(world, 20 if quick else 60, seed=0)
            tracker = tracker_for(world)
            seen = sum(d.seen for rgb, depth in frames
                       for d in tracker.track(rgb, depth).values())
            base = _per_call(_baseline(frames), 100 if quick else 600)
            repeat = 100 if quick else 600
            warm = _per_call(_tracking(tracker, frames, cold=False), repeat)
            cold = _per_call(_tracking(tracker, frames, cold=True), repeat)
            rows.append(_row(f'tracker {width}x{height}, tracking (2 targets, 3D)',
                             1000.0 * warm, 'ms/frame', 1000.0 * base, target))
            rows.append(_row(f'tracker {width}x{height}, cold search every frame',
                             1000.0 * cold, 'ms/frame', 1000.0 * base, target))
            rows.append(_row(f'targets located over the {len(frames)} tracked '
                             f'{width}x{height} frames', seen, 'detections'))

    n_trials = 40 if quick else 120
    cases = [(320, 240, {})]
    if not quick:
        cases += [(640, 480, {}),
                  (320, 240, {'depth_noise_m': 0.002, 'depth_encoding': '16UC1'})]
    for width, height, noise in cases:
        summary = summarize(evaluate_accuracy(n_trials, seed=0, width=width, height=height,
                                              **noise))
        label = f'{width}x{height}' + (', 2 mm depth noise, 16UC1 mm' if noise else '')
        for name, stats in summary.items():
            case = f'3D error {label}, {name}, {stats["seen"]} unoccluded of {n_trials}'
            rows.append(_row(case + ', median', 1000.0 * stats['median_m'], 'mm',
                             target='<= 2'))
            rows.append(_row(case + ', p90', 1000.0 * stats['p90_m'], 'mm', target='<= 5'))
            rows.append(_row(case + ', max', 1000.0 * stats['max_m'], 'mm'))
            rows.append(_row(f'positions returned {label}, {name} (occluded or not)',
                             stats['returned'], f'of {n_trials}'))
    return rows
