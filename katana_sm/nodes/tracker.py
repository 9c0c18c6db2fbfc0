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
``tracker``: an RGB-D camera's frames to the hand's and the ball's positions.

It listens to what any RGB-D camera driver publishes: ``/camera/image_raw``
(``rgb8``, ``bgr8``; ``rgba8``/``bgra8`` lose their alpha),
``/camera/depth/image_raw`` registered to it (``32FC1`` in metres, ``16UC1`` in
millimetres) and ``/camera/camera_info`` (``k``; the images are taken as
undistorted). A colour and a depth image are paired by their stamps (equal,
or within ``sync_slop_s``). Each object (``objects``: ``hand``, the marker on
the tool centre point, and ``target``, the ball) is a sphere of known radius
and an HSV range (:class:`katana_sm.vision.tracker.SphereTracker`); its centre
is put in the arm's base frame by the camera pose parameters
(``camera_position``, ``camera_orientation`` as x, y, z, w: ``T_base_optical``)
and published as ``geometry_msgs/PointStamped`` in ``frame_id``, stamped with
the image's stamp: the hand on ``hand_position`` (relative: ``/dsm/hand_position``
in the ``/dsm`` namespace), the ball on ``/target_position``.

An object not found, partly hidden (blob area far from a whole sphere's),
touching the border or without depth is not published: the frame's
``diagnostics`` (``diagnostic_msgs/DiagnosticArray``, one WARN status per
missing object, with the reason) say why, and a summary follows every
``diagnostics_period_s``. Malformed images are dropped with a throttled warning.

``image_qos: sensor_data`` (default) subscribes best effort, which matches
every camera driver; ``reliable`` loses no frame to a reliable publisher (a
lock-step simulation).
"""

import time

from katana_sm.core.config import check, check_choice, check_range, ConfigError
from katana_sm.core.poses import pose_from_position_quaternion
from katana_sm.ros.interface import Node, run
from katana_sm.ros.messages import BadMessage, make_diagnostics, make_point, stamp_ns
from katana_sm.sim.arms import DEFAULT_CAMERA_ORIENTATION, DEFAULT_CAMERA_POSITION
from katana_sm.vision.geometry import check_camera_matrix
from katana_sm.vision.image import DEPTH_SCALE, image_array
from katana_sm.vision.tracker import COLOR_ENCODINGS, DEFAULT_TARGETS, SphereTarget
from katana_sm.vision.tracker import SphereTracker
import numpy as np

#: Where each object is published by default.
DEFAULT_TOPICS = {'hand': 'hand_position', 'target': '/target_position'}
_WARN = 1


class Tracker(Node):
    """The tracker node."""

    def __init__(self):
        super().__init__('tracker')
        p = self.declare_parameters({
            'objects': ['hand', 'target'],
            'frame_id': 'base_link',
            'camera_position': list(DEFAULT_CAMERA_POSITION),
            'camera_orientation': list(DEFAULT_CAMERA_ORIENTATION),
            'min_area_ratio': 0.8,
            'max_area_ratio': 1.25,
            'min_area_px': 6,
            'max_fit_rms': 0.25,
            'sync_slop_s': 0.0,
            'queue_size': 5,
            'image_qos': 'sensor_data',
            'diagnostics_period_s': 1.0,
        })
        self.params = p
        check_range('sync_slop_s', p['sync_slop_s'], 0.0, 10.0)
        check_range('queue_size', p['queue_size'], 1, 1000)
        check_choice('image_qos', p['image_qos'], ('sensor_data', 'reliable'))
        check_range('diagnostics_period_s', p['diagnostics_period_s'], 0.0, 3600.0,
                    low_open=True)
        known = [t.name for t in DEFAULT_TARGETS]
        for name in p['objects']:
            check_choice('objects', name, known)
        check('objects', len(p['objects']) == len(set(p['objects'])) > 0,
              'needs distinct object names, at least one')
        targets, self.topics = [], {}
        for default in DEFAULT_TARGETS:
            q = self.declare_parameters({
                default.name + '.radius_m': default.radius_m,
                default.name + '.hsv_low': list(default.hsv_low),
                default.name + '.hsv_high': list(default.hsv_high),
                default.name + '.topic': DEFAULT_TOPICS[default.name]})
            if default.name not in p['objects']:
                continue
            try:
                targets.append(SphereTarget(default.name, q[default.name + '.radius_m'],
                                            q[default.name + '.hsv_low'],
                                            q[default.name + '.hsv_high']))
            except (ValueError, TypeError) as err:
                raise ConfigError(default.name, str(err)) from None
            self.topics[default.name] = q[default.name + '.topic']
        for key, size in (('camera_position', 3), ('camera_orientation', 4)):
            values = np.asarray(p[key], dtype=float)
            if values.shape != (size,) or not np.all(np.isfinite(values)):
                raise ConfigError(key, f'needs {size} finite numbers, got {p[key]!r}')
        try:
            pose = pose_from_position_quaternion(p['camera_position'], p['camera_orientation'])
            self.tracker = SphereTracker(
                targets, camera_pose=pose, min_area_ratio=p['min_area_ratio'],
                max_area_ratio=p['max_area_ratio'], min_area_px=p['min_area_px'],
                max_fit_rms=p['max_fit_rms'])
        except ValueError as err:
            raise ConfigError('tracker', str(err)) from None

        self._slop_ns = int(round(p['sync_slop_s'] * 1e9))
        self._colors = []   # (stamp_ns, array, encoding), oldest first
        self._depths = []   # (stamp_ns, array, metres per unit)
        self._camera = None  # (K, width, height)
        self.frames = 0
        self.dropped = 0
        self.unpaired = 0
        self.seen = {t.name: 0 for t in targets}
        self.missed = {t.name: {} for t in targets}
        self._seconds = 0.0
        self._last = {}

        self.point_pubs = {name: self.create_publisher('geometry_msgs/msg/PointStamped', topic)
                           for name, topic in self.topics.items()}
        self.diag_pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                              'diagnostics')
        reliable = p['image_qos'] == 'reliable'
        depth = p['queue_size']
        self.create_subscription('sensor_msgs/msg/Image', '/camera/image_raw', self.on_color,
                                 depth=depth, reliable=reliable)
        self.create_subscription('sensor_msgs/msg/Image', '/camera/depth/image_raw',
                                 self.on_depth, depth=depth, reliable=reliable)
        self.create_subscription('sensor_msgs/msg/CameraInfo', '/camera/camera_info',
                                 self.on_camera_info, depth=depth, reliable=reliable)
        self.create_timer(p['diagnostics_period_s'], self.publish_summary)

    # -- inputs ----------------------------------------------------------------------------

    def _drop(self, what, err):
        self.dropped += 1
        self.logger.warning(f'dropped {what}: {err}', throttle_duration_sec=2.0,
                            throttle_key=what)

    @staticmethod
    def _pixels(msg, allowed, what):
        try:
            array, encoding = image_array(int(msg.height), int(msg.width), str(msg.encoding),
                                          int(msg.step), msg.data, bool(msg.is_bigendian))
        except ValueError as err:
            raise BadMessage(f'{what}: {err}') from None
        if encoding not in allowed:
            raise BadMessage(f'{what} has encoding {msg.encoding!r}; expected one of '
                             f'{sorted(allowed)}')
        if array.size == 0:
            raise BadMessage(f'{what} is empty')
        return array, encoding

    def _keep(self, queue, item):
        queue.append(item)
        queue.sort(key=lambda entry: entry[0])
        while len(queue) > self.params['queue_size']:
            queue.pop(0)
            self.unpaired += 1

    def on_color(self, msg):
        try:
            array, encoding = self._pixels(msg, COLOR_ENCODINGS, 'colour image')
        except BadMessage as err:
            return self._drop('a colour image', err)
        self._keep(self._colors, (stamp_ns(msg.header), array, encoding))
        self.try_pair()

    def on_depth(self, msg):
        try:
            array, encoding = self._pixels(msg, DEPTH_SCALE, 'depth image')
        except BadMessage as err:
            return self._drop('a depth image', err)
        self._keep(self._depths, (stamp_ns(msg.header), array, DEPTH_SCALE[encoding]))
        self.try_pair()

    def on_camera_info(self, msg):
        try:
            K = check_camera_matrix(list(msg.k))
        except ValueError as err:
            return self._drop('a camera_info', err)
        if any(abs(float(v)) > 1e-12 for v in msg.d):
            self.logger.warning('camera_info has distortion coefficients; the images are '
                                'taken as undistorted (use image_rect topics)', once=True)
        self._camera = (K, int(msg.width), int(msg.height))
        self.try_pair()

    # -- frames ----------------------------------------------------------------------------

    def try_pair(self):
        """Track the newest colour and depth images whose stamps match; forget older ones."""
        if self._camera is None:
            if self._colors and self._depths:
                self.logger.warning('no camera_info yet: frames wait for the intrinsics',
                                    throttle_duration_sec=5.0)
            return
        for color in reversed(self._colors):
            matches = [d for d in self._depths if abs(d[0] - color[0]) <= self._slop_ns]
            if not matches:
                continue
            depth = min(matches, key=lambda d: abs(d[0] - color[0]))
            before = len(self._colors) + len(self._depths)
            self._colors = [c for c in self._colors if c[0] > color[0]]
            self._depths = [d for d in self._depths if d[0] > depth[0]]
            self.unpaired += before - len(self._colors) - len(self._depths) - 2
            self.process(color, depth)
            return

    def process(self, color, depth):
        stamp, image, encoding = color
        _, depth_image, scale = depth
        K, width, height = self._camera
        if image.shape[:2] != (height, width) or depth_image.shape != image.shape[:2]:
            return self._drop('a frame', f'colour {image.shape[:2]}, depth '
                              f'{depth_image.shape} and camera_info ({height}, {width}) '
                              'sizes differ')
        started = time.perf_counter()
        try:
            detections = self.tracker.track(image, depth_image, K, encoding, scale)
        except ValueError as err:
            return self._drop('a frame', err)
        self._seconds += time.perf_counter() - started
        self.frames += 1
        missing = []
        for name, detection in detections.items():
            self._last[name] = detection.reason
            if detection.seen:
                self.seen[name] += 1
                self.point_pubs[name].publish(make_point(self, detection.position, stamp,
                                                         self.params['frame_id']))
            else:
                reasons = self.missed[name]
                reasons[detection.reason] = reasons.get(detection.reason, 0) + 1
                missing.append(detection)
        if missing:
            self.diag_pub.publish(self._frame_diagnostics(stamp, missing))

    # -- reporting -------------------------------------------------------------------------

    def _frame_diagnostics(self, stamp, missing):
        statuses = []
        for detection in missing:
            values = {'reason': detection.reason, 'stamp_ns': stamp,
                      'area_px': detection.area_px,
                      'area_ratio': f'{detection.area_ratio:.3f}',
                      'pixel': 'none' if detection.pixel is None else
                      f'{detection.pixel[0]:.1f},{detection.pixel[1]:.1f}'}
            msg = make_diagnostics(self, stamp, f'tracker/{detection.name}', values,
                                   level=_WARN, message=f'{detection.name} not published: '
                                   f'{detection.reason}')
            statuses.extend(msg.status)
        msg.status = statuses
        return msg

    def publish_summary(self):
        values = {'frames': self.frames, 'dropped_messages': self.dropped,
                  'unpaired_images': self.unpaired,
                  'camera_info': self._camera is not None,
                  'mean_track_ms': f'{1e3 * self._seconds / max(1, self.frames):.3f}'}
        for name in self.seen:
            values[f'{name}.seen'] = self.seen[name]
            for reason, count in sorted(self.missed[name].items()):
                values[f'{name}.{reason}'] = count
            values[f'{name}.last'] = self._last.get(name, 'none')
        all_seen = all(reason == 'ok' for reason in self._last.values()) and self._last
        self.diag_pub.publish(make_diagnostics(
            self, int(self.now_s() * 1e9), 'tracker', values, level=0 if all_seen else _WARN,
            message='ok' if all_seen else 'an object was not seen in the last frame'))


def main(args=None):
    run(Tracker, args)


if __name__ == '__main__':
    main()
