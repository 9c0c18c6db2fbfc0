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

"""Messages to arrays and back; each ``read_*`` raises :class:`BadMessage` saying what is wrong."""

import math

import numpy as np


class BadMessage(ValueError):
    """An incoming message is malformed; the text says how."""


def stamp_ns(header):
    """Return a header's stamp in integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def set_stamp(header, ns):
    """Set a header's stamp from integer nanoseconds."""
    header.stamp.sec = int(ns // 1_000_000_000)
    header.stamp.nanosec = int(ns % 1_000_000_000)


def read_joint_positions(msg, joint_names):
    """Return the positions of ``joint_names`` from a ``sensor_msgs/JointState``, in order."""
    names = list(msg.name)
    positions = list(msg.position)
    if len(names) != len(positions):
        raise BadMessage(f'joint_states has {len(names)} names but {len(positions)} '
                         'positions')
    missing = [j for j in joint_names if j not in names]
    if missing:
        unknown = [n for n in names if n not in joint_names]
        raise BadMessage(f'joint_states lacks joints {missing}'
                         + (f' (has unknown joints {unknown})' if unknown else ''))
    out = np.array([positions[names.index(j)] for j in joint_names], dtype=float)
    if not np.all(np.isfinite(out)):
        raise BadMessage(f'joint_states has non-finite positions: {out.tolist()}')
    return out


def read_point(msg, what):
    """Return a ``geometry_msgs/PointStamped`` as a finite array ``(3,)``."""
    p = msg.point
    out = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(out)):
        raise BadMessage(f'{what} has non-finite coordinates: {out.tolist()}')
    return out


def read_array(msg, n, what, low=-math.inf, high=math.inf):
    """Return a ``std_msgs/Float64MultiArray``'s data: ``n`` finite values in range."""
    data = np.asarray(list(msg.data), dtype=float)
    if data.shape != (n,):
        raise BadMessage(f'{what} has {data.size} values, expected {n}')
    if not np.all(np.isfinite(data)):
        raise BadMessage(f'{what} has non-finite values: {data.tolist()}')
    if np.any(data < low) or np.any(data > high):
        raise BadMessage(f'{what} has values outside [{low}, {high}]: {data.tolist()}')
    return data


def make_float_array(node, values, label='joints'):
    """Return a ``std_msgs/Float64MultiArray`` holding ``values`` as one labelled dimension."""
    array_cls = node.message_type('std_msgs/msg/Float64MultiArray')
    layout_cls = node.message_type('std_msgs/msg/MultiArrayLayout')
    dim_cls = node.message_type('std_msgs/msg/MultiArrayDimension')
    values = [float(v) for v in values]
    layout = layout_cls(dim=[dim_cls(label=label, size=len(values), stride=len(values))],
                        data_offset=0)
    return array_cls(layout=layout, data=values)


def make_point(node, xyz, ns, frame_id):
    """Return a ``geometry_msgs/PointStamped``."""
    msg = node.message_type('geometry_msgs/msg/PointStamped')()
    set_stamp(msg.header, ns)
    msg.header.frame_id = frame_id
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


def make_diagnostics(node, ns, name, values, level=0, message=''):
    """Return a ``diagnostic_msgs/DiagnosticArray``: one status (level 0-3) of ``values``."""
    array_cls = node.message_type('diagnostic_msgs/msg/DiagnosticArray')
    status_cls = node.message_type('diagnostic_msgs/msg/DiagnosticStatus')
    kv_cls = node.message_type('diagnostic_msgs/msg/KeyValue')
    msg = array_cls()
    set_stamp(msg.header, ns)
    status = status_cls(level=bytes([level]), name=name, message=message,
                        hardware_id=node.fully_qualified_name,
                        values=[kv_cls(key=str(k), value=str(v)) for k, v in values.items()])
    msg.status = [status]
    return msg


def read_diagnostics(msg):
    """Return ``{status name: {key: value}}`` from a ``diagnostic_msgs/DiagnosticArray``."""
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}
