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

"""geometry_msgs/msg: Point and PointStamped."""

from cyclonedds.idl.types import float64
from katana_sm.ros.msg._base import default, IdlStruct, message
from katana_sm.ros.msg.std_msgs import Header


@message('RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881')
class Point(IdlStruct, typename='geometry_msgs::msg::dds_::Point_'):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@message('RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897')
class PointStamped(IdlStruct, typename='geometry_msgs::msg::dds_::PointStamped_'):
    header: Header = default(Header)
    point: Point = default(Point)
