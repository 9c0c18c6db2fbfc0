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

"""Our DDS types put on the wire exactly what rosbags (Jazzy definitions) serialises."""

import dataclasses

from katana_sm.ros.msg import all_types, message_class
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores
from samples import samples

STORE = get_typestore(Stores.ROS2_JAZZY)
SAMPLES = samples()
CASES = [(name, i) for name, messages in SAMPLES.items() for i in range(len(messages))]


def to_rosbags(message):
    """Convert one of our messages to the rosbags object of the same type."""
    name = type(message).__ros_type__
    _, fields = STORE.fielddefs[name]
    values = {}
    for field_name, desc in fields:
        value = getattr(message, field_name)
        kind = desc[0].name
        if kind == 'NAME':
            value = to_rosbags(value)
        elif kind == 'BASE' and desc[1][0] == 'byte':
            value = value[0]
        elif kind in ('SEQUENCE', 'ARRAY'):
            inner = desc[1][0]
            if inner[0].name == 'NAME':
                value = [to_rosbags(v) for v in value]
            elif inner[1][0] in ('uint8', 'char'):  # a ROS char is a uint8
                value = np.frombuffer(bytes(value), dtype=np.uint8)
            elif inner[1][0] != 'string':
                value = np.asarray(value, dtype=inner[1][0])
        values[field_name] = value
    return STORE.types[name](**values)


def test_every_required_type_has_samples():
    required = {'builtin_interfaces/msg/Time', 'builtin_interfaces/msg/Duration',
                'std_msgs/msg/Header', 'std_msgs/msg/String', 'std_msgs/msg/MultiArrayDimension',
                'std_msgs/msg/MultiArrayLayout', 'std_msgs/msg/Float64MultiArray',
                'sensor_msgs/msg/JointState', 'sensor_msgs/msg/Image',
                'sensor_msgs/msg/CameraInfo', 'sensor_msgs/msg/RegionOfInterest',
                'trajectory_msgs/msg/JointTrajectory', 'trajectory_msgs/msg/JointTrajectoryPoint',
                'geometry_msgs/msg/Point', 'geometry_msgs/msg/PointStamped',
                'diagnostic_msgs/msg/KeyValue', 'diagnostic_msgs/msg/DiagnosticStatus',
                'diagnostic_msgs/msg/DiagnosticArray', 'rmw_dds_common/msg/Gid',
                'rmw_dds_common/msg/NodeEntitiesInfo',
                'rmw_dds_common/msg/ParticipantEntitiesInfo'}
    assert set(all_types()) == required
    assert set(SAMPLES) == required


@pytest.mark.parametrize('name', sorted(all_types()))
def test_fields_are_named_and_ordered_as_in_the_ros_definition(name):
    ours = [f.name for f in dataclasses.fields(message_class(name))]
    assert ours == [field_name for field_name, _ in STORE.fielddefs[name][1]]


@pytest.mark.parametrize('name', sorted(all_types()))
def test_dds_type_name_and_hash_follow_jazzy(name):
    cls = message_class(name)
    package, _, type_name = name.split('/')
    assert cls.__idl_typename__ == f'{package}::msg::dds_::{type_name}_'
    assert cls.__idl_annotations__['extensibility'] == 'final'
    assert cls.__ros_type_hash__ == STORE.hash_rihs01(name)


@pytest.mark.parametrize('name,index', CASES)
def test_serialised_bytes_equal_rosbags_serialize_cdr(name, index):
    message = SAMPLES[name][index]
    ours = message.serialize()
    theirs = bytes(STORE.serialize_cdr(to_rosbags(message), name))
    assert ours[:4] == b'\x00\x01\x00\x00'  # CDR little endian: XCDR1, not XCDR2
    assert ours == theirs


@pytest.mark.parametrize('name,index', CASES)
def test_rosbags_bytes_deserialise_to_the_same_message(name, index):
    message = SAMPLES[name][index]
    theirs = bytes(STORE.serialize_cdr(to_rosbags(message), name))
    assert type(message).deserialize(theirs) == message


def test_image_data_of_any_bytes_like_type_serialises_the_same():
    image = SAMPLES['sensor_msgs/msg/Image'][1]
    reference = image.serialize()
    pixels = np.frombuffer(image.data, dtype=np.uint8)
    for data in (bytearray(image.data), pixels, memoryview(image.data)):
        assert dataclasses.replace(image, data=data).serialize() == reference


def test_diagnostic_levels_are_one_byte_like_rclpy():
    status_class = message_class('diagnostic_msgs/msg/DiagnosticStatus')
    assert (status_class.OK, status_class.WARN, status_class.ERROR, status_class.STALE) == (
        b'\x00', b'\x01', b'\x02', b'\x03')
    assert status_class().level == status_class.OK


def test_unknown_message_type_error_lists_the_known_ones():
    with pytest.raises(ValueError, match='sensor_msgs/msg/JointState'):
        message_class('sensor_msgs/msg/PointCloud2')
    with pytest.raises(ValueError, match='pkg/msg/Type'):
        message_class('JointState')


def test_image_data_takes_the_one_copy_bytes_path():
    from katana_sm.ros.msg.sensor_msgs import IMAGE_FAST_PATH
    image = SAMPLES['sensor_msgs/msg/Image'][1]
    assert IMAGE_FAST_PATH, 'cyclonedds internals changed: Image.data falls back to a list'
    assert isinstance(type(image).deserialize(image.serialize()).data, bytes)
