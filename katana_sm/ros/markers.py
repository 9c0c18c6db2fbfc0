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
The viewer's shapes (:mod:`katana_sm.core.view`) as ``visualization_msgs/MarkerArray``, and back.

Each shape is one marker (``id`` 0, its name the namespace) in the fixed frame, posed at
the arm's offset with its points in the arm's base frame (docs/viewing.md).
:func:`read_marker_array` reads any object with a MarkerArray's fields (rclpy's or a bag
reader's), so the bag analysis needs no ROS.
"""

import dataclasses

from katana_sm.core.view import Shape
from katana_sm.ros.messages import set_stamp, stamp_ns
import numpy as np

#: ``visualization_msgs/Marker`` types and actions (its constants).
TYPES = {'line_strip': 4, 'line_list': 5, 'sphere_list': 7, 'points': 8, 'text': 9}
KIND_OF_TYPE = {number: kind for kind, number in TYPES.items()}
ADD, DELETE = 0, 2


def marker_array(node, shapes, frame_id, offset, stamp):
    """Return a MarkerArray of ``shapes`` at ``offset`` (m) in ``frame_id``, stamped (ns)."""
    marker_cls = node.message_type('visualization_msgs/msg/Marker')
    point_cls = node.message_type('geometry_msgs/msg/Point')
    colour_cls = node.message_type('std_msgs/msg/ColorRGBA')
    ox, oy, oz = (float(v) for v in offset)
    markers = []
    for shape in shapes:
        marker = marker_cls(ns=shape.ns, id=0)
        set_stamp(marker.header, stamp)
        marker.header.frame_id = frame_id
        marker.pose.orientation.w = 1.0
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = ox, oy, oz
        if shape.kind == 'delete':
            marker.action = DELETE
            markers.append(marker)
            continue
        marker.action = ADD
        marker.type = TYPES[shape.kind]
        marker.color = colour_cls(r=shape.colour[0], g=shape.colour[1], b=shape.colour[2],
                                  a=shape.colour[3])
        marker.text = shape.text
        scale = float(shape.scale)
        if shape.kind == 'text':
            x, y, z = shape.points[0].tolist() if len(shape.points) else (0.0, 0.0, 0.0)
            marker.pose.position.x, marker.pose.position.y = ox + x, oy + y
            marker.pose.position.z = oz + z
            marker.scale.z = scale
        else:
            marker.scale.x = marker.scale.y = marker.scale.z = scale
            marker.points = [point_cls(x=x, y=y, z=z) for x, y, z in shape.points.tolist()]
            if shape.colours is not None:
                marker.colors = [colour_cls(r=r, g=g, b=b, a=a)
                                 for r, g, b, a in shape.colours.tolist()]
        markers.append(marker)
    return node.message_type('visualization_msgs/msg/MarkerArray')(markers=markers)


@dataclasses.dataclass(frozen=True)
class MarkerView:
    """One marker read back: its shape (points in the arm's frame) and pose position (m)."""

    shape: Shape
    offset: np.ndarray
    frame_id: str
    stamp_ns: int

    @property
    def world_points(self):
        """The points in the fixed frame (m)."""
        return self.offset + self.shape.points


def read_marker_array(msg):
    """Return the :class:`MarkerView` list of a MarkerArray, skipping types we never send."""
    views = []
    for marker in msg.markers:
        p = marker.pose.position
        offset = np.array([p.x, p.y, p.z], dtype=float)
        ns = str(marker.ns)
        if int(marker.action) == DELETE:
            shape = Shape(ns, 'delete')
        elif int(marker.type) in KIND_OF_TYPE:
            kind = KIND_OF_TYPE[int(marker.type)]
            colour = (marker.color.r, marker.color.g, marker.color.b, marker.color.a)
            if kind == 'text':
                shape = Shape(ns, kind, np.zeros((1, 3)), colour, marker.scale.z,
                              text=str(marker.text))
            else:
                points = np.array([(q.x, q.y, q.z) for q in marker.points],
                                  dtype=float).reshape(-1, 3)
                colours = None
                if len(marker.colors):
                    colours = np.array([(c.r, c.g, c.b, c.a) for c in marker.colors],
                                       dtype=float).reshape(-1, 4)
                    if len(colours) != len(points):
                        colours = None  # a foreign marker; its colours are not ours to fix
                shape = Shape(ns, kind, points, colour, marker.scale.x, colours,
                              text=str(marker.text))
        else:
            continue
        views.append(MarkerView(shape, offset, str(marker.header.frame_id),
                                stamp_ns(marker.header)))
    return views
