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
rmw_dds_common/msg: what a ROS 2 participant tells the others of its nodes.

Every rmw_cyclonedds participant publishes a ``ParticipantEntitiesInfo`` on the
DDS topic ``ros_discovery_info``: its GID and, for each of its nodes, the name,
the namespace and the GIDs of the node's readers and writers. That is where
``ros2 node list`` and ``ros2 node info`` learn which node owns which endpoint.
In Jazzy a GID is the entity's 16-byte DDS GUID.
"""

from cyclonedds.idl.types import array, bounded_str, sequence, uint8
from katana_sm.ros.msg._base import default, IdlStruct, message, seq

GID_SIZE = 16


@message('RIHS01_a8e2f2bd4b156011c7ed7618c1db625ac341c2dc3ff09b8dd107f33f20dcec07')
class Gid(IdlStruct, typename='rmw_dds_common::msg::dds_::Gid_'):
    """``char[16] data``: ``bytes`` of length 16 here, 16 octets on the wire."""

    data: array[uint8, GID_SIZE] = b'\x00' * GID_SIZE


@message('RIHS01_8ecbfcad87fa92b9c1458f525b5faf5bf7cab9427a92524d72a394112992b5ab')
class NodeEntitiesInfo(IdlStruct, typename='rmw_dds_common::msg::dds_::NodeEntitiesInfo_'):
    node_namespace: bounded_str[256] = ''
    node_name: bounded_str[256] = ''
    reader_gid_seq: sequence[Gid] = seq()
    writer_gid_seq: sequence[Gid] = seq()


@message('RIHS01_e725f4a506958c79f95dd693b965722c57b19cd18e7eff984f49561b93dc985d')
class ParticipantEntitiesInfo(IdlStruct,
                              typename='rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_'):
    gid: Gid = default(Gid)
    node_entities_info_seq: sequence[NodeEntitiesInfo] = seq()
