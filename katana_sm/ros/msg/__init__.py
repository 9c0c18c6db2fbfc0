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
ROS 2 Jazzy message types as Cyclone DDS types, wire-compatible with rmw_cyclonedds.

:func:`message_class` looks a type up by its ROS name (``'sensor_msgs/msg/JointState'``
or ``'sensor_msgs/JointState'``).
"""

from katana_sm.ros.msg import builtin_interfaces, diagnostic_msgs, geometry_msgs  # noqa: F401
from katana_sm.ros.msg import rmw_dds_common, sensor_msgs, std_msgs, trajectory_msgs  # noqa: F401
from katana_sm.ros.msg._base import REGISTRY
from katana_sm.ros.names import normalize_type_name


def message_class(name):
    """
    Return the DDS class of a ROS message type.

    :param name: e.g. ``'sensor_msgs/msg/JointState'``.
    :raises ValueError: for a name not in the supported set (the error lists it).
    """
    key = normalize_type_name(name)
    try:
        return REGISTRY[key]
    except KeyError:
        known = ', '.join(sorted(REGISTRY))
        raise ValueError(f'message type {name!r} is not available on the DDS backend '
                         f'(known: {known})') from None


def all_types():
    """Return ``{ros_name: class}`` for every supported type."""
    return dict(REGISTRY)
