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

"""trajectory_msgs/msg: JointTrajectory and JointTrajectoryPoint."""

from cyclonedds.idl.types import float64, sequence
from katana_sm.ros.msg._base import default, IdlStruct, message, seq
from katana_sm.ros.msg.builtin_interfaces import Duration
from katana_sm.ros.msg.std_msgs import Header


@message('RIHS01_de8907036d8bd45aac6f30cc9044a3d4a329c42cbf719aff7d95a584cfa532d7')
class JointTrajectoryPoint(IdlStruct,
                           typename='trajectory_msgs::msg::dds_::JointTrajectoryPoint_'):
    positions: sequence[float64] = seq()
    velocities: sequence[float64] = seq()
    accelerations: sequence[float64] = seq()
    effort: sequence[float64] = seq()
    time_from_start: Duration = default(Duration)


@message('RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e')
class JointTrajectory(IdlStruct, typename='trajectory_msgs::msg::dds_::JointTrajectory_'):
    header: Header = default(Header)
    joint_names: sequence[str] = seq()
    points: sequence[JointTrajectoryPoint] = seq()
