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

"""A malformed message is dropped with a warning naming the problem, and the node lives."""

import math

from nodes_support import float_array, joint_state, JOINTS, point
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(120)

#: Nodes throttle their drop warning to one per 2 s per call site and topic: a second
#: warning from the same one must wait past it.
THROTTLE_S = 2.2


def task_event(probe, **values):
    """Return an ``/experiment/events`` message of the reaching task with ``values``."""
    status = probe.message('diagnostic_msgs/msg/DiagnosticStatus', name='reaching_task',
                           values=[probe.message('diagnostic_msgs/msg/KeyValue', key=k, value=v)
                                   for k, v in values.items()])
    return probe.message('diagnostic_msgs/msg/DiagnosticArray', status=[status])


def expect_warning(probe, node, publish, pattern, level='WARN'):
    """Publish a bad message, wait for the warning that names it, check the node lives."""
    start = len(node.log())
    publish()
    found = node.wait_log(r'\[' + level + r'\].*' + pattern, timeout_s=15.0, start=start)
    assert found, f'no {level} matching {pattern!r}:\n{node.log()[start:]}'
    assert node.alive(), node.log()
    probe.spin_for(0.3)
    assert node.alive(), node.log()


def test_arm_sim_drops_nan_short_and_misnamed_commands_and_still_moves(start_node, probe):
    arm = start_node('katana_sm.nodes.arm_sim', namespace='/arm',
                     parameters={'mode': 'realtime', 'watchdog_s': 0.5})
    states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states')
    velocity = probe.publisher('std_msgs/msg/Float64MultiArray',
                               '/arm/forward_velocity_controller/commands')
    position = probe.publisher('std_msgs/msg/Float64MultiArray',
                               '/arm/forward_position_controller/commands')
    trajectory = probe.publisher('trajectory_msgs/msg/JointTrajectory',
                                 '/arm/joint_trajectory_controller/joint_trajectory')
    for pub in (velocity, position, trajectory):
        assert probe.wait_matched(pub), arm.log()
    assert probe.spin_until(lambda: states, 30.0)
    start = len(states)
    rest = np.array(states[-1][1].position)

    expect_warning(probe, arm, lambda: velocity.publish(
        float_array(probe, [math.nan, 0.5, 0.5, 0.5])),
        r'dropped a velocity command: velocity command has non-finite values')
    probe.spin_for(THROTTLE_S)  # the next is a velocity command's again
    expect_warning(probe, arm, lambda: velocity.publish(float_array(probe, [0.5, 0.5])),
                   r'dropped a velocity command: velocity command has 2 values, expected 4')
    expect_warning(probe, arm, lambda: position.publish(
        float_array(probe, [0.1, 0.2, 0.3, math.inf])),
        r'dropped a position command: position command has non-finite values')
    point_msg = probe.message('trajectory_msgs/msg/JointTrajectoryPoint',
                              positions=[0.0, 0.0, 0.0, 0.0])
    expect_warning(probe, arm, lambda: trajectory.publish(probe.message(
        'trajectory_msgs/msg/JointTrajectory', joint_names=['a', 'b', 'c', 'd'],
        points=[point_msg])), r"dropped a trajectory command: trajectory joints \['a'")

    # None of them moved the arm.
    moved = np.array([list(m.position) for _, m in states[start:]])
    assert np.all(moved == rest)
    # And it still takes a good command.
    count = len(states)
    probe.spin_for(0.5, every_s=0.05,
                   action=lambda: velocity.publish(float_array(probe, [0.4, 0, 0, 0])))
    assert states[-1][1].velocity[0] == pytest.approx(0.4)
    assert states[-1][1].position[0] > rest[0] + 0.05
    assert len(states) > count and arm.alive()


def test_a_controller_drops_misnamed_states_nan_hands_and_bad_phases_and_still_answers(
        start_node, probe):
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters={'mode': 'realtime'})
    commands = probe.listen('std_msgs/msg/Float64MultiArray',
                            '/arm/forward_velocity_controller/commands')
    pubs = {name: probe.publisher(kind, topic) for name, kind, topic in (
        ('joints', 'sensor_msgs/msg/JointState', '/arm/joint_states'),
        ('hand', 'geometry_msgs/msg/PointStamped', '/arm/hand_position'),
        ('babble', 'std_msgs/msg/Float64MultiArray', '/arm/babble_commands'),
        ('phase', 'std_msgs/msg/String', '/experiment/phase'),
        ('events', 'diagnostic_msgs/msg/DiagnosticArray', '/experiment/events'))}
    for pub in pubs.values():
        assert probe.wait_matched(pub), ctrl.log()
    theta = [0.0, 1.0, 0.0, 0.0]

    # Another arm's joints: not a message to drop in silence but an error naming both
    # lists (controller.joints and what the arm reports), and the arm is not moved.
    expect_warning(probe, ctrl, lambda: pubs['joints'].publish(
        joint_state(probe, theta, names=('j1', 'j2', 'j3', 'j4'))),
        r"not moving the arm: joint_states lacks \['katana_motor1_pan_joint'.*"
        r"controller.joints.*joint_states carries \['j1', 'j2', 'j3', 'j4'\]", level='ERROR')
    expect_warning(probe, ctrl, lambda: pubs['joints'].publish(
        joint_state(probe, theta[:3], names=JOINTS)),
        r'dropped a malformed joint_states message: joint_states has 4 names but 3 positions')
    expect_warning(probe, ctrl, lambda: pubs['hand'].publish(
        point(probe, [0.3, math.nan, 0.2])),
        r'dropped a malformed hand_position message: hand_position has non-finite')
    expect_warning(probe, ctrl, lambda: pubs['babble'].publish(
        float_array(probe, [2.0, 0.0, 0.0, 0.0])),
        r'dropped a malformed babble_commands message: babble_commands has values outside')
    expect_warning(probe, ctrl, lambda: pubs['phase'].publish(
        probe.message('std_msgs/msg/String', data='dance')),
        r"dropped a malformed /experiment/phase message: .*'dance'")
    # The task's events, which the viewer's markers follow.
    expect_warning(probe, ctrl, lambda: pubs['events'].publish(task_event(
        probe, event='start', step='soon', tool='False', stops='8')),
        r"dropped a malformed /experiment/events message: .*'soon'")
    assert not commands, 'a malformed input led to a command'

    # Well-formed inputs: it answers a babbling step with that step as velocities.
    pubs['phase'].publish(probe.message('std_msgs/msg/String', data='babble'))
    pubs['joints'].publish(joint_state(probe, theta))
    pubs['hand'].publish(point(probe, [0.3, 0.0, 0.4]))
    pubs['babble'].publish(float_array(probe, [1.0, 0.0, -1.0, 0.0]))
    assert probe.spin_until(lambda: commands, 15.0), ctrl.log()
    # step 0.01 rad per cycle at 100 Hz: 1 rad/s
    np.testing.assert_allclose(commands[0][1].data, [1.0, 0.0, -1.0, 0.0], atol=1e-12)
    assert ctrl.alive()
