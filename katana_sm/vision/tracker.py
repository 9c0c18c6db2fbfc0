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
Colour-sphere tracking in RGB-D images: the hand marker and the target ball.

Input is what any RGB-D camera driver publishes: a colour image (``rgb8`` or
``bgr8``), a depth image registered to it (``32FC1`` in metres or ``16UC1`` in
millimetres; 0, NaN or inf mean no depth), and the intrinsics ``K`` of
``camera_info``. Each target is a sphere of known radius and an HSV colour
range. For each one the tracker finds the largest blob of its colour,
back-projects the blob's depth pixels to 3D surface points, fits a sphere of the
known radius to them (so the centre is recovered, not the visible surface), and
compares the blob's area with the area a whole sphere would cover at that
place. A blob much smaller than that is partly hidden and is not returned as a
position; neither is one that touches the image border or has no usable depth.
The centre is finally expressed in the arm's base frame through the camera
pose ``T_base_optical``.

Speed: a first search runs on a subsampled image; afterwards each target is
looked for in a window around its last blob, at full resolution. Only these
windows are converted to HSV.
"""

import dataclasses
import math

from katana_sm.core.poses import check_pose
from katana_sm.vision.geometry import back_project, check_camera_matrix
from katana_sm.vision.geometry import fit_sphere_known_radius, sphere_silhouette_area_px
import numpy as np


def _import_cv2():
    try:
        import cv2
    except ImportError as error:  # pragma: no cover - depends on the machine
        raise ImportError('the tracker needs OpenCV: pip install opencv-python-headless '
                          '(or katana_sm[sim])') from error
    return cv2


REASON_OK = 'ok'
REASON_NOT_FOUND = 'not_found'
REASON_OCCLUDED = 'occluded'
REASON_TOO_LARGE = 'too_large'
REASON_AT_BORDER = 'at_border'
REASON_NO_DEPTH = 'no_depth'
REASON_BAD_FIT = 'bad_fit'

COLOR_ENCODINGS = ('rgb8', 'bgr8')


@dataclasses.dataclass(frozen=True)
class SphereTarget:
    """
    A coloured sphere to track.

    :param name: its name (``hand``, ``target``).
    :param radius_m: its radius (m).
    :param hsv_low: lower HSV bound, OpenCV convention (H in [0, 179], S and V
        in [0, 255]). A hue range with ``hsv_low[0] > hsv_high[0]`` wraps
        through 0 (for reds).
    :param hsv_high: upper HSV bound.
    """

    name: str
    radius_m: float
    hsv_low: tuple
    hsv_high: tuple

    def __post_init__(self):
        if not (isinstance(self.radius_m, (int, float)) and 0.001 <= self.radius_m <= 1.0):
            raise ValueError(f'target {self.name!r}: radius_m must be in [0.001, 1] m, '
                             f'got {self.radius_m!r}')
        for key in ('hsv_low', 'hsv_high'):
            value = tuple(int(v) for v in getattr(self, key))
            if len(value) != 3 or not (0 <= value[0] <= 179 and 0 <= value[1] <= 255
                                       and 0 <= value[2] <= 255):
                raise ValueError(f'target {self.name!r}: {key} must be (H<=179, S<=255, '
                                 f'V<=255), got {getattr(self, key)!r}')
            object.__setattr__(self, key, value)
        if self.hsv_low[1] > self.hsv_high[1] or self.hsv_low[2] > self.hsv_high[2]:
            raise ValueError(f'target {self.name!r}: hsv_low must not exceed hsv_high in S, V')

    @classmethod
    def from_rgb(cls, name, radius_m, rgb, hue_tolerance_deg=16.0, min_saturation=110,
                 min_value=50):
        """
        Build a target from its nominal colour (three floats in [0, 1]).

        :param hue_tolerance_deg: accepted hue deviation either side (degrees).
        :param min_saturation: lowest accepted saturation (0-255).
        :param min_value: lowest accepted value (0-255): shading darkens a sphere.
        """
        r, g, b = (float(c) for c in rgb[:3])
        high, low = max(r, g, b), min(r, g, b)
        if high - low < 1e-6:
            raise ValueError(f'target {name!r}: a grey colour has no hue to track')
        if high == r:
            hue = 60.0 * (((g - b) / (high - low)) % 6.0)
        elif high == g:
            hue = 60.0 * ((b - r) / (high - low) + 2.0)
        else:
            hue = 60.0 * ((r - g) / (high - low) + 4.0)
        low_h = int(math.floor((hue - hue_tolerance_deg) / 2.0)) % 180
        high_h = int(math.ceil((hue + hue_tolerance_deg) / 2.0)) % 180
        return cls(name, radius_m, (low_h, min_saturation, min_value), (high_h, 255, 255))


# The defaults match katana_sm.sim's colours: a blue marker on the hand, an orange ball.
DEFAULT_TARGETS = (
    SphereTarget('hand', 0.025, (100, 110, 50), (119, 255, 255)),
    SphereTarget('target', 0.035, (5, 110, 50), (22, 255, 255)),
)


@dataclasses.dataclass
class Detection:
    """
    What the tracker made of one target in one frame.

    ``position`` (3,) is the sphere's centre in the base frame (m) and is set
    only when ``reason == 'ok'``; the other fields are for diagnostics and
    drawing (``pixel`` is the blob's centroid (u, v), ``area_px`` its size,
    ``expected_area_px`` what a whole sphere would cover there).
    """

    name: str
    reason: str
    position: np.ndarray = None
    camera_position: np.ndarray = None
    pixel: tuple = None
    area_px: int = 0
    expected_area_px: float = math.nan
    radius_px: float = math.nan
    fit_rms_m: float = math.nan

    @property
    def seen(self):
        """Whether the target's position is known (``position`` is set)."""
        return self.reason == REASON_OK

    @property
    def area_ratio(self):
        """Blob area over the expected area of a whole sphere (nan if unknown)."""
        if not self.expected_area_px > 0:
            return math.nan
        return self.area_px / self.expected_area_px

    def as_dict(self):
        """Return plain values, for a diagnostics message or a log."""
        return {'name': self.name, 'reason': self.reason, 'seen': self.seen,
                'position': None if self.position is None else self.position.tolist(),
                'pixel': None if self.pixel is None else list(self.pixel),
                'area_px': int(self.area_px), 'expected_area_px': float(self.expected_area_px),
                'area_ratio': float(self.area_ratio), 'fit_rms_m': float(self.fit_rms_m)}


class SphereTracker:
    """
    Find coloured spheres of known radii in RGB-D frames and locate them in 3D.

    :param targets: the :class:`SphereTarget` s to look for (default
        :data:`DEFAULT_TARGETS`: ``hand`` and ``target``).
    :param camera_pose: ``T_base_optical`` (4, 4), the camera's optical frame
        (z forward, x right, y down) in the arm's base frame. Default identity
        (positions in the optical frame).
    :param camera_matrix: ``K`` (3, 3) or 9 values; may also be given per frame.
    :param min_area_ratio: blobs smaller than this share of a whole sphere's
        area are reported ``occluded``.
    :param max_area_ratio: blobs larger than this share are ``too_large``
        (another object of the same colour touches it, or the radius is wrong).
    :param min_area_px: smaller blobs are noise (``not_found``).
    :param max_fit_rms: a fit whose rms residual exceeds this share of the
        radius is not a sphere (``bad_fit``).
    :param coarse_step: subsampling of the first search (pixels); default
        ``max(1, min(width, height) // 120)``.
    :param roi_margin: window half-size around the last blob, as a share of the
        image width, beyond the blob's own extent.
    :param use_roi: search windows around the last blobs (else the whole frame
        every time).
    """

    def __init__(self, targets=DEFAULT_TARGETS, camera_pose=None, camera_matrix=None,
                 min_area_ratio=0.8, max_area_ratio=1.25, min_area_px=6, max_fit_rms=0.25,
                 coarse_step=None, roi_margin=0.05, use_roi=True):
        self._cv2 = _import_cv2()
        self.targets = tuple(targets)
        names = [t.name for t in self.targets]
        if not self.targets or len(set(names)) != len(names):
            raise ValueError(f'targets must be non-empty with distinct names, got {names}')
        if not 0.0 < min_area_ratio < 1.0 < max_area_ratio:
            raise ValueError('need 0 < min_area_ratio < 1 < max_area_ratio, got '
                             f'{min_area_ratio!r}, {max_area_ratio!r}')
        self.min_area_ratio = float(min_area_ratio)
        self.max_area_ratio = float(max_area_ratio)
        self.min_area_px = int(min_area_px)
        self.max_fit_rms = float(max_fit_rms)
        if coarse_step is not None and not (isinstance(coarse_step, int) and coarse_step >= 1):
            raise ValueError(f'coarse_step must be a positive integer, got {coarse_step!r}')
        self.coarse_step = coarse_step
        self.roi_margin = float(roi_margin)
        self.use_roi = bool(use_roi)
        self.camera_pose = np.eye(4) if camera_pose is None else check_pose(camera_pose)
        self.camera_matrix = None if camera_matrix is None else check_camera_matrix(
            camera_matrix)
        self._last = {}

    def set_camera_pose(self, camera_pose):
        """Set ``T_base_optical`` (4, 4)."""
        self.camera_pose = check_pose(camera_pose)

    def set_camera_matrix(self, camera_matrix):
        """Set ``K`` (3, 3 or 9 values), e.g. from ``camera_info``."""
        self.camera_matrix = check_camera_matrix(camera_matrix)

    def reset(self):
        """Forget the last blobs (the next frame is searched whole)."""
        self._last = {}

    # ---- one frame -----------------------------------------------------------------------

    def track(self, image, depth, camera_matrix=None, encoding='rgb8', depth_scale=None):
        """
        Locate every target in one RGB-D frame.

        :param image: (H, W, 3) uint8 colour image.
        :param depth: (H, W) depth registered to ``image``: float (m) or uint16 (mm).
        :param camera_matrix: ``K`` for this frame (default the one set before).
        :param encoding: ``rgb8`` or ``bgr8``.
        :param depth_scale: metres per depth unit (default 1 for floats,
            0.001 for uint16).
        :return: ``{name: Detection}``.
        """
        cv2 = self._cv2
        if encoding not in COLOR_ENCODINGS:
            raise ValueError(f'encoding must be one of {COLOR_ENCODINGS}, got {encoding!r}')
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError(f'image must be (H, W, 3) uint8, got {image.shape} {image.dtype}')
        depth = np.asarray(depth)
        if depth.shape != image.shape[:2]:
            raise ValueError(f'depth shape {depth.shape} differs from the image shape '
                             f'{image.shape[:2]} (depth must be registered to colour)')
        if depth_scale is None:
            if depth.dtype == np.uint16:
                depth_scale = 0.001
            elif np.issubdtype(depth.dtype, np.floating):
                depth_scale = 1.0
            else:
                raise ValueError(f'depth must be float (m) or uint16 (mm), got {depth.dtype}')
        K = check_camera_matrix(camera_matrix) if camera_matrix is not None \
            else self.camera_matrix
        if K is None:
            raise ValueError('no camera matrix: pass camera_matrix or call set_camera_matrix')
        frame = _Frame(cv2, image, depth, float(depth_scale), K,
                       cv2.COLOR_RGB2HSV if encoding == 'rgb8' else cv2.COLOR_BGR2HSV,
                       self.coarse_step or max(1, min(image.shape[:2]) // 120))
        return {t.name: self._track_one(frame, t) for t in self.targets}

    def _track_one(self, frame, target):
        height, width = frame.shape
        blob = None
        last = self._last.get(target.name) if self.use_roi else None
        if last is not None:
            u, v, radius = last
            half = 2.0 * radius + self.roi_margin * width + 2.0
            blob = self._blob(frame, target, int(u - half), int(v - half),
                              int(u + half) + 1, int(v + half) + 1)
        if blob is None:
            box = frame.coarse_box(target)
            if box is not None:
                blob = self._blob(frame, target, *box)
        if blob is None:
            self._last.pop(target.name, None)
            return Detection(target.name, REASON_NOT_FOUND)
        detection = self._locate(frame, target, *blob)
        self._last[target.name] = (detection.pixel[0], detection.pixel[1],
                                   max(1.0, math.sqrt(detection.area_px / math.pi)))
        return detection

    def _blob(self, frame, target, x0, y0, x1, y1):
        """Return ``(xs, ys, touches_border)`` of the largest blob in a window, or None."""
        height, width = frame.shape
        for _ in range(3):
            x0, y0 = max(0, x0), max(0, y0)
            x1, y1 = min(width, x1), min(height, y1)
            if x1 - x0 < 2 or y1 - y0 < 2:
                return None
            blob = _largest_blob(self._cv2, frame.mask(target, x0, y0, x1, y1),
                                 self.min_area_px)
            if blob is None:
                return None
            xs, ys, (left, top, right, bottom) = blob
            grow = [left == 0 and x0 > 0, top == 0 and y0 > 0,
                    right == x1 - x0 and x1 < width, bottom == y1 - y0 and y1 < height]
            if not any(grow):
                break
            # The blob reaches the window's edge: widen the window and look again.
            extra = max(right - left, bottom - top)
            x0, y0 = x0 - extra * grow[0], y0 - extra * grow[1]
            x1, y1 = x1 + extra * grow[2], y1 + extra * grow[3]
        border = x0 + left == 0 or y0 + top == 0 or x0 + right == width or y0 + bottom == height
        return xs + x0, ys + y0, border

    def _locate(self, frame, target, xs, ys, border):
        radius = target.radius_m
        area = len(xs)
        pixel = (float(xs.mean()), float(ys.mean()))
        detection = Detection(target.name, REASON_NO_DEPTH, pixel=pixel, area_px=area,
                              radius_px=math.sqrt(area / math.pi))
        z = frame.depth[ys, xs].astype(np.float64) * frame.depth_scale
        valid = np.isfinite(z) & (z > 0)
        if valid.sum() < max(3, 0.3 * area):
            return detection
        points = back_project(frame.K, xs[valid], ys[valid], z[valid])
        centre, rms, _ = fit_sphere_known_radius(points, radius, outlier_m=0.5 * radius)
        detection.fit_rms_m = rms
        detection.camera_position = centre
        detection.expected_area_px = sphere_silhouette_area_px(frame.K, centre, radius)
        if not (np.all(np.isfinite(centre)) and centre[2] > 0 and rms <= self.max_fit_rms
                * radius and detection.expected_area_px > 0):
            detection.reason = REASON_BAD_FIT
        elif border:
            detection.reason = REASON_AT_BORDER
        elif detection.area_ratio < self.min_area_ratio:
            detection.reason = REASON_OCCLUDED
        elif detection.area_ratio > self.max_area_ratio:
            detection.reason = REASON_TOO_LARGE
        else:
            detection.reason = REASON_OK
            detection.position = self.camera_pose[:3, :3] @ centre + self.camera_pose[:3, 3]
        if detection.expected_area_px > 0:
            detection.radius_px = math.sqrt(detection.expected_area_px / math.pi)
        return detection


class _Frame:
    """One frame's data and its lazily computed coarse HSV image."""

    def __init__(self, cv2, image, depth, depth_scale, K, code, step):
        self.cv2, self.image, self.depth = cv2, image, depth
        self.depth_scale, self.K, self.code, self.step = depth_scale, K, code, step
        self.shape = image.shape[:2]
        self._coarse = None

    def _in_range(self, hsv, target):
        cv2 = self.cv2
        low, high = target.hsv_low, target.hsv_high
        if low[0] <= high[0]:
            return cv2.inRange(hsv, low, high)
        return cv2.inRange(hsv, low, (179, high[1], high[2])) | \
            cv2.inRange(hsv, (0, low[1], low[2]), high)

    def mask(self, target, x0, y0, x1, y1):
        hsv = self.cv2.cvtColor(self.image[y0:y1, x0:x1], self.code)
        return self._in_range(hsv, target)

    def coarse_box(self, target):
        """Return a full-resolution window around the largest coarse blob, or None."""
        cv2, s = self.cv2, self.step
        if self._coarse is None:
            small = self.image if s == 1 else cv2.resize(
                self.image, (self.shape[1] // s, self.shape[0] // s),
                interpolation=cv2.INTER_NEAREST)
            self._coarse = cv2.cvtColor(small, self.code)
        blob = _largest_blob(cv2, self._in_range(self._coarse, target), 1)
        if blob is None:
            return None
        left, top, right, bottom = blob[2]
        pad = 2 * s + 2
        return left * s - pad, top * s - pad, right * s + pad, bottom * s + pad


def _largest_blob(cv2, mask, min_area):
    """
    Return ``(xs, ys, (left, top, right, bottom))`` of the largest blob of ``mask``.

    When the mask's pixels fill a good part of their bounding box they are
    taken as one blob (the usual case, and cheap); otherwise connected
    components pick the largest. ``None`` if it has fewer than ``min_area`` pixels.
    """
    points = cv2.findNonZero(mask)
    if points is None or len(points) < min_area:
        return None
    left, top, w, h = cv2.boundingRect(points)
    if len(points) >= 0.5 * w * h:
        points = points.reshape(-1, 2)
        return points[:, 0], points[:, 1], (left, top, left + w, top + h)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[k, cv2.CC_STAT_AREA] < min_area:
        return None
    ys, xs = np.nonzero(labels == k)
    left, top = int(stats[k, cv2.CC_STAT_LEFT]), int(stats[k, cv2.CC_STAT_TOP])
    return xs, ys, (left, top, left + int(stats[k, cv2.CC_STAT_WIDTH]),
                    top + int(stats[k, cv2.CC_STAT_HEIGHT]))
