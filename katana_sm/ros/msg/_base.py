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
How a ROS 2 message becomes a Cyclone DDS type, the way rmw_cyclonedds puts it on the wire.

A message class is a ``@final`` :class:`cyclonedds.idl.IdlStruct` dataclass whose DDS
type name is ``pkg::msg::dds_::Type_`` and whose fields, in order, are the fields of the
ROS message definition, so ``Type(field=value)`` and ``msg.field`` read the same as with
rclpy's generated classes. Conventions where the Python value differs from the IDL type:

- ``byte`` fields are ``bytes`` of length 1 (as in rclpy), on the wire one octet;
- ``uint8[]`` (``Image.data``) is declared ``sequence<octet>`` but (de)serialised as
  ``bytes`` by :func:`bytes_fast_path`: the same CDR, one copy instead of one Python
  int per byte (~0.3 ms instead of ~50 ms for a 640x480 RGB frame).
"""

import dataclasses

from cyclonedds.idl import IdlStruct
from cyclonedds.idl._machinery import BytesMachine
from cyclonedds.idl.annotations import final

#: 'pkg/msg/Type' -> class, filled once at import by :func:`message`.
REGISTRY = {}


def dds_to_ros_name(dds_name):
    """Return the ROS name of a DDS type: ``pkg::msg::dds_::Type_`` -> ``pkg/msg/Type``."""
    package, kind, dds, name = dds_name.split('::')
    if dds != 'dds_' or not name.endswith('_'):
        raise ValueError(f'{dds_name!r} is not a ROS 2 DDS type name (pkg::msg::dds_::Type_)')
    return f'{package}/{kind}/{name[:-1]}'


def message(type_hash):
    """
    Make a class a ROS 2 message type on DDS and register it.

    The class gives its DDS type name as ``typename='pkg::msg::dds_::Type_'``; the ROS
    name (``pkg/msg/Type``) is derived from it.

    :param type_hash: the type's Jazzy ``RIHS01_...`` hash (a test checks it against
        rosbags), put in every endpoint's USER_DATA as rmw_cyclonedds does.
    :return: a class decorator applying ``@final`` and ``@dataclass``.
    """
    def decorate(cls):
        cls = dataclasses.dataclass(final(cls))
        cls.__ros_type__ = dds_to_ros_name(cls.__idl_typename__)
        cls.__ros_type_hash__ = type_hash
        REGISTRY[cls.__ros_type__] = cls
        return cls
    return decorate


def bytes_fast_path(cls, field):
    """
    Make a ``sequence<uint8>`` field of ``cls`` (de)serialise as one ``bytes`` block.

    The type's XTypes description keeps saying ``sequence<octet>``; only cyclonedds's
    Python (de)serialiser for the field is swapped for its ``bytes`` one, whose CDR is
    identical (uint32 length, then the octets).

    :return: True if done; False if this cyclonedds version's internals differ (the
        field then works, slowly, as a list of ints).
    """
    try:
        cls.__idl__.populate()
        machines = (cls.__idl__.v1_machine, cls.__idl__.v2_machine)
        for machine in machines:
            if field not in machine.members_machines:
                return False
        for machine in machines:
            machine.members_machines[field] = BytesMachine()
    except AttributeError:
        return False
    return True


def default(factory):
    """Return a field default built fresh for each message (nested messages, sequences)."""
    return dataclasses.field(default_factory=factory)


def seq():
    """Return a sequence field defaulting to an empty list."""
    return dataclasses.field(default_factory=list)


def zeros(n):
    """Return a fixed-size ``float64[n]`` field defaulting to zeros."""
    return dataclasses.field(default_factory=lambda: [0.0] * n)


__all__ = ['IdlStruct', 'REGISTRY', 'bytes_fast_path', 'default', 'message', 'dds_to_ros_name',
           'seq', 'zeros']
