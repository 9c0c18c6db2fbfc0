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
One controller driving a real Katana through its ros2_control stack.

The arm's stack (e.g. the Katana 400 6M180 ros2_control system) publishes
``/joint_states`` from its joint_state_broadcaster and takes positions through a
JointTrajectoryController at about 7 Hz, so the controller writes a short
``trajectory_msgs/JointTrajectory`` there (``controller.interface: trajectory``);
velocity and position forward controllers work too. The hand and the target come
from the camera tracker (``hand_position``, ``/target_position``). Only the
remappings change with respect to the simulated graph; no code does.

``ros2 launch katana_sm hardware.launch.py model:=dsm
trajectory_topic:=/katana_arm_controller/joint_trajectory``
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    model = LaunchConfiguration('model')
    args = [
        DeclareLaunchArgument('model', default_value='dsm',
                              description='as, dsm or rl'),
        DeclareLaunchArgument('interface', default_value='trajectory',
                              description='velocity, position or trajectory'),
        DeclareLaunchArgument('rate_hz', default_value='7.0',
                              description="control rate, the arm controller's own"),
        DeclareLaunchArgument('joint_states_topic', default_value='/joint_states'),
        DeclareLaunchArgument('trajectory_topic',
                              default_value='/joint_trajectory_controller/joint_trajectory'),
        DeclareLaunchArgument('velocity_topic',
                              default_value='/forward_velocity_controller/commands'),
        DeclareLaunchArgument('position_topic',
                              default_value='/forward_position_controller/commands'),
        DeclareLaunchArgument('checkpoint', default_value='',
                              description='model checkpoint to start from and save to'),
        DeclareLaunchArgument('thread_priority', default_value='0',
                              description='SCHED_FIFO priority 1-99, as the controller '
                                          "manager's (0: normal scheduling)"),
    ]
    controller = Node(
        package='katana_sm', executable=[model, '_controller'], namespace=model,
        output='screen',
        parameters=[{'mode': 'realtime',
                     'controller.interface': LaunchConfiguration('interface'),
                     'controller.rate_hz': LaunchConfiguration('rate_hz'),
                     'controller.trajectory_horizon_s': 0.3,
                     'checkpoint': LaunchConfiguration('checkpoint'),
                     'thread_priority': LaunchConfiguration('thread_priority')}],
        remappings=[
            ('joint_states', LaunchConfiguration('joint_states_topic')),
            ('joint_trajectory_controller/joint_trajectory',
             LaunchConfiguration('trajectory_topic')),
            ('forward_velocity_controller/commands', LaunchConfiguration('velocity_topic')),
            ('forward_position_controller/commands', LaunchConfiguration('position_topic')),
            ('babble_commands', '/babble_commands'),
        ])
    return LaunchDescription(args + [controller])
