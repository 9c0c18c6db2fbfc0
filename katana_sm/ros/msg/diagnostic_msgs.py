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

"""diagnostic_msgs/msg: KeyValue, DiagnosticStatus and DiagnosticArray."""

from cyclonedds.idl.types import array, sequence, uint8
from katana_sm.ros.msg._base import default, IdlStruct, message, seq
from katana_sm.ros.msg.std_msgs import Header


@message('RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42')
class KeyValue(IdlStruct, typename='diagnostic_msgs::msg::dds_::KeyValue_'):
    key: str = ''
    value: str = ''


@message('RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4')
class DiagnosticStatus(IdlStruct, typename='diagnostic_msgs::msg::dds_::DiagnosticStatus_'):
    """``level`` is a ``byte``: ``bytes`` of length 1, as in rclpy (``DiagnosticStatus.OK``)."""

    OK = b'\x00'
    WARN = b'\x01'
    ERROR = b'\x02'
    STALE = b'\x03'

    # array<octet, 1> has the wire form of one octet and takes rclpy's bytes value.
    level: array[uint8, 1] = b'\x00'
    name: str = ''
    message: str = ''
    hardware_id: str = ''
    values: sequence[KeyValue] = seq()


@message('RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e')
class DiagnosticArray(IdlStruct, typename='diagnostic_msgs::msg::dds_::DiagnosticArray_'):
    header: Header = default(Header)
    status: sequence[DiagnosticStatus] = seq()
