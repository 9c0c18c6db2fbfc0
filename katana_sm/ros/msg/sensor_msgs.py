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

"""sensor_msgs/msg: JointState, Image, CameraInfo and RegionOfInterest."""

from cyclonedds.idl.types import array, float64, sequence, uint32, uint8
from katana_sm.ros.msg import _fastcdr
from katana_sm.ros.msg._base import bytes_fast_path, default, IdlStruct, message, seq, zeros
from katana_sm.ros.msg.builtin_interfaces import Time
from katana_sm.ros.msg.std_msgs import (Float64MultiArray, Header, MultiArrayDimension,
                                        MultiArrayLayout)


@message('RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e')
class JointState(IdlStruct, typename='sensor_msgs::msg::dds_::JointState_'):
    header: Header = default(Header)
    name: sequence[str] = seq()
    position: sequence[float64] = seq()
    velocity: sequence[float64] = seq()
    effort: sequence[float64] = seq()


_fastcdr.install(Float64MultiArray, JointState, Header, Time, MultiArrayLayout,
                 MultiArrayDimension)


@message('RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47')
class Image(IdlStruct, typename='sensor_msgs::msg::dds_::Image_'):
    """
    A camera image; ``data`` is any bytes-like object.

    bytes, bytearray, ``array('B')``, memoryview or a C-contiguous numpy array given to
    the constructor (of any shape and dtype: its raw bytes are taken) are sent without a
    Python-level copy; received images have ``bytes``.
    """

    header: Header = default(Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ''
    is_bigendian: uint8 = 0
    step: uint32 = 0
    # Declared sequence<octet> (what the XTypes type object says); serialised as bytes.
    data: sequence[uint8] = b''

    def __post_init__(self):
        if not isinstance(self.data, (bytes, bytearray)):
            self.data = memoryview(self.data).cast('B')


#: Whether Image.data takes the one-copy path (False: cyclonedds changed its internals).
IMAGE_FAST_PATH = bytes_fast_path(Image, 'data')


@message('RIHS01_ad16bcba5f9131dcdba6fbded19f726f5440e3c513b4fb586dd3027eeed8abb1')
class RegionOfInterest(IdlStruct, typename='sensor_msgs::msg::dds_::RegionOfInterest_'):
    x_offset: uint32 = 0
    y_offset: uint32 = 0
    height: uint32 = 0
    width: uint32 = 0
    do_rectify: bool = False


@message('RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275')
class CameraInfo(IdlStruct, typename='sensor_msgs::msg::dds_::CameraInfo_'):
    header: Header = default(Header)
    height: uint32 = 0
    width: uint32 = 0
    distortion_model: str = ''
    d: sequence[float64] = seq()
    k: array[float64, 9] = zeros(9)
    r: array[float64, 9] = zeros(9)
    p: array[float64, 12] = zeros(12)
    binning_x: uint32 = 0
    binning_y: uint32 = 0
    roi: RegionOfInterest = default(RegionOfInterest)
