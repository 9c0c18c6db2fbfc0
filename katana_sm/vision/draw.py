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

"""Drawing the tracker's detections on a frame, and the demo figure."""

import math

from katana_sm.vision.tracker import _import_cv2
import numpy as np

_OK_RGB = (0, 150, 0)
_REJECTED_RGB = (210, 0, 0)
_TEXT_RGB = (20, 20, 20)


def draw_detections(image, detections, encoding='rgb8', scale=1):
    """
    Return a copy of ``image`` with the detections drawn on it.

    A returned position gets a green circle of the sphere's expected size, a
    cross at the blob's centroid and its base-frame coordinates in mm; a
    rejected blob gets a red circle and the reason; a target not found is
    listed in the top-left corner.

    :param image: (H, W, 3) uint8.
    :param detections: ``{name: Detection}`` from :meth:`SphereTracker.track`.
    :param encoding: ``rgb8`` or ``bgr8`` (the colours are drawn to match).
    :param scale: integer upscaling of the frame before drawing, for legibility.
    :return: the annotated image, (H * scale, W * scale, 3) uint8.
    """
    cv2 = _import_cv2()
    scale = int(scale)
    if scale < 1:
        raise ValueError(f'scale must be a positive integer, got {scale!r}')
    out = np.ascontiguousarray(image, dtype=np.uint8)
    if scale > 1:
        out = cv2.resize(out, (out.shape[1] * scale, out.shape[0] * scale),
                         interpolation=cv2.INTER_NEAREST)
    else:
        out = out.copy()

    def colour(rgb):
        return rgb if encoding == 'rgb8' else rgb[::-1]

    font, size = cv2.FONT_HERSHEY_SIMPLEX, 0.3 + 0.12 * scale
    thick = 1
    missing, taken = [], []
    for detection in detections.values():
        if detection.pixel is None:
            missing.append(f'{detection.name}: {detection.reason}')
            continue
        u, v = ((c + 0.5) * scale - 0.5 for c in detection.pixel)
        centre = (int(round(u)), int(round(v)))
        radius = detection.radius_px if math.isfinite(detection.radius_px) else 3.0
        rgb = _OK_RGB if detection.seen else _REJECTED_RGB
        cv2.circle(out, centre, max(2, int(round(radius * scale)) + thick), colour(rgb), thick,
                   cv2.LINE_AA)
        cv2.drawMarker(out, centre, colour(rgb), cv2.MARKER_CROSS, max(4, 2 * scale), 1)
        if detection.seen:
            x, y, z = (1000.0 * detection.position).tolist()
            label = f'{detection.name} ({x:.0f}, {y:.0f}, {z:.0f}) mm'
        else:
            label = f'{detection.name}: {detection.reason} ({detection.area_ratio:.2f})'
        origin = [centre[0] + int(radius * scale) + 4 * scale, centre[1] + 3 * scale]
        (width, height), _ = cv2.getTextSize(label, font, size, thick)
        if origin[0] + width > out.shape[1]:
            origin[0] = max(0, centre[0] - int(radius * scale) - 4 * scale - width)
        # Move the label down until it clears the ones already written.
        while any(origin[0] < x1 and x0 < origin[0] + width and origin[1] - height - 3 < y1
                  and y0 < origin[1] + 3 for x0, y0, x1, y1 in taken):
            origin[1] += height + 4
        taken.append((origin[0], origin[1] - height - 3, origin[0] + width, origin[1] + 3))
        _text(cv2, out, label, tuple(origin), size, colour(rgb), thick)
    for row, text in enumerate(missing):
        _text(cv2, out, text, (4 * scale, (10 + 10 * row) * scale), size, colour(_TEXT_RGB),
              thick)
    return out


def _text(cv2, image, text, origin, size, rgb, thick):
    """Write ``text`` on a light box so it reads on any background."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    (width, height), base = cv2.getTextSize(text, font, size, thick)
    x, y = origin
    box = image[max(0, y - height - 2):y + base, max(0, x - 2):x + width + 2]
    box[...] = (0.35 * box + 0.65 * 255).astype(np.uint8)
    cv2.putText(image, text, origin, font, size, rgb, thick, cv2.LINE_AA)


def save_detection_figure(path, seed=0, width=320, height=240, scale=2, want='seen'):
    """
    Render one simulated scene, track it, draw the detections and write a PNG.

    The scene is the first of a seeded series of random reachable postures
    (ball at another reachable point) in which both spheres are seen
    (``want='seen'``), or in which one is found but rejected, e.g. as
    occluded (``want='rejected'``).

    :param path: output file (``.png``).
    :param seed: seed of the scene's generator.
    :param width: rendered width (pixels).
    :param height: rendered height (pixels).
    :param scale: upscaling of the drawn figure (the frame is rendered at
        ``width`` x ``height``).
    :param want: ``seen`` or ``rejected``.
    :return: ``{name: (Detection, ground-truth position (3,))}``.
    """
    if want not in ('seen', 'rejected'):
        raise ValueError(f"want must be 'seen' or 'rejected', got {want!r}")
    cv2 = _import_cv2()
    from katana_sm.sim.camera import Intrinsics
    from katana_sm.sim.world import PybulletKatana
    from katana_sm.vision.evaluation import random_reachable_posture, tracker_for

    rng = np.random.default_rng(seed)
    with PybulletKatana(intrinsics=Intrinsics.from_fov(width, height, 60.0)) as world:
        for _ in range(200):
            random_reachable_posture(world, rng, min_height=world.ball_radius + 0.02)
            world.place_ball(world.tcp_position())
            random_reachable_posture(world, rng)
            rgb, depth = world.render()
            detections = tracker_for(world).track(rgb, depth)
            if want == 'seen' and all(d.seen for d in detections.values()):
                break
            if want == 'rejected' and any(not d.seen and d.pixel is not None
                                          for d in detections.values()):
                break
        truth = {'hand': world.tcp_position(), 'target': world.ball_position()}
    figure = draw_detections(rgb, detections, scale=scale)
    if not cv2.imwrite(str(path), cv2.cvtColor(figure, cv2.COLOR_RGB2BGR)):
        raise OSError(f'could not write {path}')
    return {name: (d, truth[name]) for name, d in detections.items()}
