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

"""std_msgs/msg: Header, String, Float64MultiArray and its layout."""

from cyclonedds.idl.types import float64, sequence, uint32
from katana_sm.ros.msg._base import default, IdlStruct, message, seq
from katana_sm.ros.msg.builtin_interfaces import Time


@message('RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01')
class Header(IdlStruct, typename='std_msgs::msg::dds_::Header_'):
    stamp: Time = default(Time)
    frame_id: str = ''


@message('RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18')
class String(IdlStruct, typename='std_msgs::msg::dds_::String_'):
    data: str = ''


@message('RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe')
class MultiArrayDimension(IdlStruct, typename='std_msgs::msg::dds_::MultiArrayDimension_'):
    label: str = ''
    size: uint32 = 0
    stride: uint32 = 0


@message('RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6')
class MultiArrayLayout(IdlStruct, typename='std_msgs::msg::dds_::MultiArrayLayout_'):
    dim: sequence[MultiArrayDimension] = seq()
    data_offset: uint32 = 0


@message('RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f')
class Float64MultiArray(IdlStruct, typename='std_msgs::msg::dds_::Float64MultiArray_'):
    layout: MultiArrayLayout = default(MultiArrayLayout)
    data: sequence[float64] = seq()
