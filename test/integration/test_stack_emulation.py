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
arm_sim as the Katana 400 6M180's ROS 2 stack, in real time on rclpy.

``config/katana_stack.yaml`` as a lab would use it: seven joints at 7 Hz with NaN
efforts, the JointTrajectoryController's refusals in its words, its following. Then
a DSM controller with ``controller.joints`` set to the stack's five arm joints drives
it: every trajectory accepted, the wrist roll held, and an arm reported past its limit
refused.
"""

import math
import os
import re

from katana_sm.core.katana import JOINT_NAMES, KatanaArm, VARIANTS
from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS, STACK_JOINT_NAMES
from nodes_support import diagnostics, float_array, stamp_s
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(180)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
STACK_YAML = os.path.join(ROOT, 'config', 'katana_stack.yaml')
#: The stack's arm (config/katana_stack.yaml): the 400 6M180, started mid-range.
HIGH_400 = VARIANTS[400].joint_high
MID = KatanaArm(variant=400).mid_posture()
PERIOD_S = 1.0 / 7.0
REFUSED = "Joints on incoming trajectory don't match the controller joints."


class Stack:
    """The emulated stack in ``/arm`` and the probe's view of it."""

    def __init__(self, start_node, probe, **parameters):
        self.node = start_node('katana_sm.nodes.arm_sim', namespace='/arm',
                               params_files=[STACK_YAML], parameters=parameters)
        self.probe = probe
        self.states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states')
        self.hands = probe.listen('geometry_msgs/msg/PointStamped', '/arm/hand_position')
        self.diags = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/diagnostics')
        self.pub = probe.publisher('trajectory_msgs/msg/JointTrajectory',
                                   '/arm/arm_controller/joint_trajectory')
        assert probe.spin_until(lambda: self.states, 30.0), self.node.log()
        assert probe.wait_matched(self.pub), self.node.log()

    def send(self, names, positions, seconds):
        probe = self.probe
        point = probe.message('trajectory_msgs/msg/JointTrajectoryPoint',
                              positions=[float(v) for v in positions],
                              time_from_start=probe.message(
                                  'builtin_interfaces/msg/Duration', sec=int(seconds),
                                  nanosec=int(round((seconds % 1.0) * 1e9))))
        self.pub.publish(probe.message('trajectory_msgs/msg/JointTrajectory',
                                       joint_names=list(names), points=[point]))

    def positions(self, since=0):
        return np.array([list(m.position) for _, m in self.states[since:]])

    def stamps(self, since=0):
        return np.array([stamp_s(m.header) for _, m in self.states[since:]])

    def last_diagnostics(self, since):
        """Wait for a diagnostics message after ``since`` (s, receive time); return it."""
        assert self.probe.spin_until(lambda: self.diags and self.diags[-1][0] > since, 5.0)
        return diagnostics(self.diags[-1][1])['arm_sim']


@pytest.fixture
def stack(start_node, probe):
    return Stack(start_node, probe)


def test_it_reports_seven_joints_at_7_hz_with_nan_efforts_and_still_fingers(stack, probe):
    start = len(stack.states)
    probe.spin_for(3.0)
    states = [m for _, m in stack.states[start:]]
    assert all(list(m.name) == list(STACK_JOINT_NAMES) for m in states)
    assert all(len(m.effort) == 7 and all(math.isnan(e) for e in m.effort) for m in states)
    assert all(len(m.velocity) == 7 and all(math.isfinite(v) for v in m.velocity)
               for m in states)
    period = np.median(np.diff(stack.stamps(start)))
    assert period == pytest.approx(PERIOD_S, rel=0.05), period
    positions = stack.positions(start)
    np.testing.assert_array_equal(positions[:, 4:], 0.0)  # roll and fingers where set
    np.testing.assert_allclose(positions[:, :4], np.broadcast_to(MID, (len(states), 4)),
                               rtol=0, atol=1e-12)
    # The camera's stand-in: the 400's true hand, stamped as its joint state.
    hand = stack.hands[-1][1]
    state = next(m for _, m in reversed(stack.states) if m.header.stamp == hand.header.stamp)
    np.testing.assert_allclose([hand.point.x, hand.point.y, hand.point.z],
                               KatanaArm(variant=400).forward(
                                   np.array(state.position[:4])), rtol=0, atol=1e-12)


def test_a_trajectory_naming_four_joints_is_refused_in_the_jtcs_words_and_counted(
        stack, probe):
    start = len(stack.states)
    for _ in range(3):
        stack.send(JOINT_NAMES, MID + 0.2, 0.3)
        probe.spin_for(0.2)
    assert stack.node.wait_log(re.escape(f'[arm_controller] {REFUSED}'), timeout_s=10.0), \
        stack.node.log()
    probe.spin_for(1.0)
    said = stack.last_diagnostics(probe.received['/arm/joint_states'][-1][0])
    assert (said['trajectories_refused'], said['trajectories_accepted']) == ('3', '0'), said
    assert said['last_refusal'] == REFUSED
    np.testing.assert_allclose(stack.positions(start)[:, :4],
                               np.broadcast_to(MID, (len(stack.states) - start, 4)),
                               rtol=0, atol=1e-12)
    # One naming a joint the controller does not own is refused by its name.
    stack.send(JOINT_NAMES + ('katana_l_finger_joint',), list(MID) + [0.1], 0.3)
    assert stack.node.wait_log(re.escape("Incoming joint katana_l_finger_joint doesn't match "
                                         "the controller's joints."), timeout_s=10.0)


def test_a_trajectory_naming_all_five_is_followed_by_interpolation_then_held(stack, probe):
    before = stack.positions()[-1]
    goal = before[:5] + np.array([0.3, -0.2, 0.25, -0.3, 0.4])
    seconds = 2.0
    start = len(stack.states)
    # In another order than the controller's: matched by name.
    order = [4, 2, 0, 3, 1]
    stack.send([ARM_CONTROLLER_JOINTS[i] for i in order], goal[order], seconds)
    assert probe.spin_until(lambda: np.allclose(stack.positions()[-1][:5], goal, rtol=0,
                                                atol=1e-12), seconds + 5.0), \
        (stack.positions()[-1], goal)
    probe.spin_for(1.0)
    path = stack.positions(start)[:, :5]
    progress = (path - before[:5]) / (goal - before[:5])
    moving = (progress > 1e-9) & (progress < 1 - 1e-9)
    # Every joint is at the same fraction of its way: a straight line in joint space.
    rows = np.flatnonzero(moving.any(axis=1))
    np.testing.assert_allclose(progress[rows], progress[rows, :1] * np.ones(5), rtol=0,
                               atol=1e-9)
    fraction = progress[:, 0]
    assert np.all(np.diff(fraction) >= -1e-12)
    # About 2 s at 7 Hz: some 14 steps of about 1/14 each, no jump.
    assert 10 <= len(rows) <= 18, len(rows)
    assert np.max(np.diff(fraction)) < 2.0 * PERIOD_S / seconds
    # Held once there, fingers untouched.
    arrived = int(np.flatnonzero(fraction >= 1 - 1e-9)[0])
    np.testing.assert_allclose(path[arrived:], np.broadcast_to(goal, path[arrived:].shape),
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(stack.positions(start)[:, 5:], 0.0)
    said = stack.last_diagnostics(probe.received['/arm/joint_states'][-1][0])
    assert (said['trajectories_accepted'], said['trajectories_refused']) == ('1', '0'), said
    assert float(said['beyond_limits_rad']) <= 0.0


def test_a_new_trajectory_replaces_the_old_from_where_the_arm_is(stack, probe):
    before = stack.positions()[-1][:5]
    far = before + np.array([0.8, 0.0, 0.0, 0.0, 0.0])
    near = before + np.array([0.0, 0.3, 0.0, 0.0, 0.0])
    stack.send(ARM_CONTROLLER_JOINTS, far, 4.0)
    probe.spin_for(1.0)
    turned_at = stack.positions()[-1][:5]
    assert 0.05 < turned_at[0] - before[0] < 0.5
    stack.send(ARM_CONTROLLER_JOINTS, near, 1.0)
    start = len(stack.states)
    assert probe.spin_until(lambda: np.allclose(stack.positions()[-1][:5], near, rtol=0,
                                                atol=1e-12), 6.0), stack.positions()[-1]
    path = stack.positions(start)[:, :5]
    # The pan goes back from where it was, never on towards the first goal: it turns
    # within a second (the new trajectory lands a period or two after it was sent, a
    # few more on a loaded machine: once 2.02 periods' worth of the first trajectory's
    # mean speed past the last state the test had seen), then only falls.
    peak = int(np.argmax(path[:, 0]))
    assert peak <= round(1.0 / PERIOD_S), path[:, 0]
    assert path[peak, 0] <= turned_at[0] + 0.8 * 7 * PERIOD_S / 4.0, path[:, 0]
    assert np.all(np.diff(path[peak:, 0]) <= 1e-12), path[:, 0]
    probe.spin_for(4.0)
    np.testing.assert_allclose(stack.positions()[-1][:5], near, rtol=0, atol=1e-12)


def test_nothing_is_clamped_and_the_diagnostics_say_how_far_past_a_limit(stack, probe):
    past = MID.copy()
    past[1] = HIGH_400[1] + 0.1
    stack.send(ARM_CONTROLLER_JOINTS, list(past) + [0.0], 0.3)
    assert probe.spin_until(lambda: np.allclose(stack.positions()[-1][:4], past, rtol=0,
                                                atol=1e-12), 5.0)
    probe.spin_for(1.2)
    said = stack.last_diagnostics(probe.received['/arm/joint_states'][-1][0])
    assert float(said['beyond_limits_rad']) == pytest.approx(0.1, abs=1e-9)
    assert said['beyond_limits_joint'] == 'katana_motor2_lift_joint'


def test_a_bad_stack_parameter_stops_arm_sim_naming_the_key(start_node):
    node = start_node('katana_sm.nodes.arm_sim', namespace='/arm', params_files=[STACK_YAML],
                      parameters={'stack.arm_joints': list(JOINT_NAMES[:3])})
    assert node.wait(timeout_s=60.0) == 1, node.log()
    assert "parameter 'stack.arm_joints'" in node.log()
    assert 'katana_motor4_lift_joint' in node.log()


# -- a controller that commands the stack's five joints ----------------------------------------


def five_joint_controller(start_node, **extra):
    parameters = {'mode': 'realtime', 'controller.interface': 'trajectory',
                  'controller.rate_hz': 7.0, 'controller.trajectory_horizon_s': 0.3,
                  'controller.joints': list(ARM_CONTROLLER_JOINTS),
                  'trajectory_controller': 'arm_controller', 'arm.variant': 400}
    parameters.update(extra)
    return start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters=parameters)


def babble(probe, seconds, command=(1.0, -1.0, 1.0, -1.0)):
    phase = probe.publisher('std_msgs/msg/String', '/experiment/phase')
    commands = probe.publisher('std_msgs/msg/Float64MultiArray', '/arm/babble_commands')
    assert probe.wait_matched(phase) and probe.wait_matched(commands)

    def tick():
        phase.publish(probe.message('std_msgs/msg/String', data='babble'))
        commands.publish(float_array(probe, command))
    probe.spin_for(seconds, every_s=PERIOD_S, action=tick)


def test_a_controller_over_the_five_arm_joints_is_followed_and_holds_the_wrist_roll(
        start_node, probe):
    stack = Stack(start_node, probe, **{'stack.other_positions': [0.3, 0.1, 0.1]})
    controller = five_joint_controller(start_node)
    start = len(stack.states)
    babble(probe, 8.0)
    said = stack.last_diagnostics(probe.received['/arm/joint_states'][-1][0])
    accepted, refused = int(said['trajectories_accepted']), int(said['trajectories_refused'])
    positions = stack.positions(start)
    moved = positions[-1, :4] - positions[0, :4]
    print(f'\n8 s of babbling at 7 Hz: {accepted} trajectories accepted, {refused} refused; '
          f'the arm moved {np.round(moved, 3).tolist()} rad '
          f'({np.abs(moved).mean() / 8.0 * PERIOD_S:.4f} rad per period for 0.01 asked)')
    assert refused == 0, said
    assert accepted >= 30, (said, controller.log())
    np.testing.assert_array_equal(positions[:, 4], 0.3)
    np.testing.assert_array_equal(positions[:, 5:], 0.1)
    assert np.all(np.sign(moved) == [1.0, -1.0, 1.0, -1.0]), moved
    assert float(said['beyond_limits_rad']) <= 0.0


def test_an_arm_reported_past_its_limit_is_not_moved_and_the_joint_is_named(
        start_node, probe):
    stack = Stack(start_node, probe)
    past = MID.copy()
    past[1] = HIGH_400[1] + 0.06
    stack.send(ARM_CONTROLLER_JOINTS, list(past) + [0.0], 0.3)
    assert probe.spin_until(lambda: np.allclose(stack.positions()[-1][:4], past, rtol=0,
                                                atol=1e-12), 5.0)
    controller = five_joint_controller(start_node)
    babble(probe, 3.0)
    assert controller.wait_log(r'not moving the arm: katana_motor2_lift_joint reports '
                               r'2\.2600 rad, 0\.0600 rad beyond its upper limit 2\.2000 rad',
                               timeout_s=10.0), controller.log()
    said = stack.last_diagnostics(probe.received['/arm/joint_states'][-1][0])
    assert said['trajectories_accepted'] == '1', said  # the probe's own
    np.testing.assert_allclose(stack.positions()[-1][:4], past, rtol=0, atol=1e-12)


def test_in_lock_step_every_trajectory_advances_the_stack_one_period_refused_or_not(
        start_node, probe):
    stack = Stack(start_node, probe, mode='lockstep')
    first = stack.states[-1][1]
    goal = list(MID + 0.7) + [0.0]
    stack.send(ARM_CONTROLLER_JOINTS, goal, 7 * PERIOD_S)
    assert probe.spin_until(lambda: stamp_s(stack.states[-1][1].header) > stamp_s(first.header),
                            10.0)
    answer = stack.states[-1][1]
    assert stamp_s(answer.header) - stamp_s(first.header) == pytest.approx(PERIOD_S, abs=1e-9)
    # Within the update, as the lock-step harness's arms: a seventh of the way.
    np.testing.assert_allclose(answer.position[:4], MID + 0.1, rtol=0, atol=1e-9)
    stack.send(JOINT_NAMES, MID, 1.0)
    assert probe.spin_until(lambda: stamp_s(stack.states[-1][1].header) >
                            stamp_s(answer.header), 10.0), 'a refusal stalled the clock'
    np.testing.assert_allclose(stack.states[-1][1].position[:4], MID + 0.2, rtol=0, atol=1e-9)
