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
The paper's set-up on ROS 2, in lock-step on the kinematic simulator.

Three arms (``/as``, ``/dsm``, ``/rl``), one babbling, one reaching task and one
recorder.

``ros2 launch katana_sm paper.launch.py [params_file:=extra.yaml]``; the extra
file is applied after ``config/paper.yaml`` (``config/demo.yaml`` shortens the
protocol).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ARMS = (('as', 'as_controller'), ('dsm', 'dsm_controller'), ('rl', 'rl_controller'))


def generate_launch_description():
    share = get_package_share_directory('katana_sm')
    paper = os.path.join(share, 'config', 'paper.yaml')
    extra = LaunchConfiguration('params_file')
    params = [paper, extra]
    nodes = [DeclareLaunchArgument(
        'params_file', default_value=os.path.join(share, 'config', 'paper.yaml'),
        description='parameter file applied after config/paper.yaml')]
    for namespace, controller in ARMS:
        nodes.append(Node(package='katana_sm', executable='arm_sim', namespace=namespace,
                          parameters=params, output='screen'))
        nodes.append(Node(package='katana_sm', executable=controller, namespace=namespace,
                          parameters=params, output='screen',
                          remappings=[('babble_commands', '/babble_commands')]))
    for executable in ('babbling', 'reaching_task', 'metrics_recorder'):
        nodes.append(Node(package='katana_sm', executable=executable, parameters=params,
                          output='screen'))
    return LaunchDescription(nodes)
