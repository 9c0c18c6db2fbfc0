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

"""The hand-written CDR of JointState and Float64MultiArray equals cyclonedds's own."""

from cyclonedds.idl._support import Endianness
from katana_sm.ros.msg.builtin_interfaces import Time
from katana_sm.ros.msg.sensor_msgs import JointState
from katana_sm.ros.msg.std_msgs import (Float64MultiArray, Header, MultiArrayDimension,
                                        MultiArrayLayout)
import numpy as np
import pytest


def _text(rng):
    # Lengths 0..6 move the alignment of what follows; non-ASCII takes two bytes.
    return ''.join(rng.choice(list('abc_\u00e9\u00fc1'), int(rng.integers(0, 7))))


def _floats(rng, high):
    return rng.normal(size=int(rng.integers(0, high))).tolist()


def _samples(seed, count=200):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        header = Header(stamp=Time(sec=int(rng.integers(-5, 2**31 - 1)),
                                   nanosec=int(rng.integers(0, 10**9))),
                        frame_id=_text(rng))
        yield JointState(header=header, name=[_text(rng) for _ in range(rng.integers(0, 5))],
                         position=_floats(rng, 5), velocity=_floats(rng, 3),
                         effort=_floats(rng, 3))
        dims = [MultiArrayDimension(label=_text(rng), size=int(rng.integers(0, 9)),
                                    stride=int(rng.integers(0, 9)))
                for _ in range(rng.integers(0, 3))]
        yield Float64MultiArray(layout=MultiArrayLayout(dim=dims,
                                                        data_offset=int(rng.integers(0, 5))),
                                data=_floats(rng, 6))


@pytest.mark.parametrize('seed', [0, 1])
def test_fast_bytes_equal_the_machinerys_both_ways(seed):
    for message in _samples(seed):
        cls = type(message)
        fast = message.serialize()
        machinery = cls.__idl__.serialize(message)
        assert fast == machinery, message
        assert cls.deserialize(machinery) == message
        assert cls.__idl__.deserialize(fast) == message


def test_numpy_data_serialises_like_a_list():
    values = np.array([0.5, -2.0, 3.25])
    assert Float64MultiArray(data=values).serialize() == \
        Float64MultiArray(data=values.tolist()).serialize()


def test_other_encodings_go_to_the_machinery():
    message = JointState(name=['a'], position=[1.0])
    xcdr2 = message.serialize(use_version_2=True)
    assert xcdr2 != message.serialize()
    assert JointState.deserialize(xcdr2) == message
    big = message.serialize(endianness=Endianness.Big)
    assert big[:2] == b'\x00\x00'
    assert JointState.deserialize(big) == message


def test_truncated_bytes_are_refused_not_misread():
    data = JointState(name=['joint_a'], position=[1.0, 2.0]).serialize()
    for cut in (6, 12, len(data) - 4):
        with pytest.raises(Exception):
            JointState.deserialize(data[:cut])
