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
Our DDS types and ROS 2 Jazzy's own rclpy read each other's bytes, value for value.

Every message type the graph uses, both ways, against ``rclpy.serialization`` (Fast
CDR's serialiser): our bytes decode in rclpy to the same values, and rclpy's bytes
decode in ours. Values are compared, not bytes: Fast CDR leaves padding bytes
uninitialised and aligns before an empty ``float64[]``, so a JointState of it can be
4 bytes longer than the same message from Cyclone DDS or rosbags.
"""

import array
import dataclasses
import importlib
import math

from katana_sm.ros.msg import message_class
import numpy as np
import pytest
from ros_support import RCLPY_MISSING
from samples import samples

pytestmark = pytest.mark.skipif(RCLPY_MISSING is not None, reason=str(RCLPY_MISSING))

SAMPLES = samples(image_size=(48, 64))
CASES = [(name, i) for name, messages in SAMPLES.items() for i in range(len(messages))]


def rclpy_class(name):
    package, _, type_name = name.split('/')
    return getattr(importlib.import_module(package + '.msg'), type_name)


def to_rclpy(message):
    """Build rclpy's message with the values of one of ours, field by field."""
    cls = rclpy_class(type(message).__ros_type__)
    out = cls()
    for field, kind in cls.get_fields_and_field_types().items():
        value = getattr(message, field)
        if dataclasses.is_dataclass(value):
            value = to_rclpy(value)
        elif isinstance(value, (list, tuple)) and value and dataclasses.is_dataclass(value[0]):
            value = [to_rclpy(v) for v in value]
        elif kind.startswith('sequence<uint8') or kind.startswith('uint8['):
            value = array.array('B', bytes(value)) if kind.startswith('sequence') else \
                np.frombuffer(bytes(value), dtype=np.uint8)
        setattr(out, field, value)
    return out


def plain(value):
    """Return ``value`` (ours or rclpy's) as plain Python: dicts, lists, numbers, str."""
    if dataclasses.is_dataclass(value):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if hasattr(type(value), 'get_fields_and_field_types'):
        return {f: plain(getattr(value, f)) for f in type(value).get_fields_and_field_types()}
    if isinstance(value, (bytes, bytearray, memoryview)) and len(value) != 1:
        return list(bytes(value))
    if isinstance(value, (array.array, np.ndarray)):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def same(a, b):
    """Compare plain values; NaN equals NaN (a message may carry one on purpose)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b) or (isinstance(a, (int, float)) and
                                             isinstance(b, (int, float)) and a == b)


@pytest.mark.parametrize('name,index', CASES)
def test_our_bytes_decode_in_rclpy_to_the_same_values(name, index):
    from rclpy.serialization import deserialize_message
    message = SAMPLES[name][index]
    decoded = deserialize_message(message.serialize(), rclpy_class(name))
    assert same(plain(decoded), plain(message)), (plain(decoded), plain(message))


@pytest.mark.parametrize('name,index', CASES)
def test_rclpy_bytes_decode_in_ours_to_the_same_values(name, index):
    from rclpy.serialization import serialize_message
    message = SAMPLES[name][index]
    theirs = serialize_message(to_rclpy(message))
    decoded = message_class(name).deserialize(theirs)
    assert same(plain(decoded), plain(message)), (plain(decoded), plain(message))


def test_the_conversion_itself_is_checked_against_rclpy_values():
    # A guard for the two tests above: the rclpy message built from ours holds our values.
    message = SAMPLES['sensor_msgs/msg/JointState'][-1]
    theirs = to_rclpy(message)
    assert list(theirs.position) == list(message.position)
    assert list(theirs.name) == list(message.name)
    assert not same(plain(theirs), plain(SAMPLES['sensor_msgs/msg/JointState'][0]))
