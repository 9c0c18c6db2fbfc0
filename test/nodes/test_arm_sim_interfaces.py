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

"""arm_sim takes velocities, positions and trajectories, always within its limits."""

from katana_sm.core.katana import JOINT_HIGH, JOINT_LOW, SPEED_LIMITS_RAD_S
from nodes_support import float_array, JOINTS, stamp_s
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(120)

LOW, HIGH, SPEED = (np.array(v) for v in (JOINT_LOW, JOINT_HIGH, SPEED_LIMITS_RAD_S))
MID = 0.5 * (LOW + HIGH)


@pytest.fixture
def arm(start_node, probe):
    node = start_node('katana_sm.nodes.arm_sim', namespace='/arm',
                      parameters={'mode': 'realtime', 'rate_hz': 100.0, 'watchdog_s': 0.5})
    states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states')
    assert probe.spin_until(lambda: states, 30.0), node.log()
    return node, states


def positions(states, since=0):
    return np.array([list(m.position) for _, m in states[since:]])


def velocities(states, since=0):
    return np.array([list(m.velocity) for _, m in states[since:]])


def assert_within_limits(states, since=0):
    pos, vel = positions(states, since), velocities(states, since)
    assert np.all(pos >= LOW - 1e-12) and np.all(pos <= HIGH + 1e-12)
    assert np.all(np.abs(vel) <= SPEED + 1e-9), np.abs(vel).max(axis=0)


def test_arm_sim_starts_mid_range_with_its_joint_names_and_velocities(arm):
    _, states = arm
    first = states[0][1]
    assert tuple(first.name) == JOINTS
    np.testing.assert_allclose(first.position, MID, atol=1e-12)
    assert list(first.velocity) == [0.0] * 4


def test_a_durable_reader_found_late_gets_the_hands_sent_before_it_and_a_volatile_not(
        arm, probe):
    # What a recorder whose discovery by the arm came late still has of the first stops.
    _, states = arm
    probe.spin_for(1.0)  # a second of hands at 100 Hz, before either reader exists
    joined = stamp_s(states[-1][1].header)
    late = {True: [], False: []}
    for latched, got in late.items():
        probe.node.create_subscription('geometry_msgs/msg/PointStamped', '/arm/hand_position',
                                       lambda m, got=got: got.append(stamp_s(m.header)),
                                       depth=1000, latched=latched)
    assert probe.spin_until(lambda: all(got and got[-1] > joined + 0.5
                                        for got in late.values()), 30.0)
    durable, volatile = late[True], late[False]
    assert sum(t < joined for t in durable) >= 50, durable[:3]
    assert durable == sorted(durable) and min(durable) <= stamp_s(states[0][1].header) + 0.05
    assert sum(t < joined - 0.1 for t in volatile) == 0, volatile[:3]


def test_velocity_commands_move_each_joint_at_its_speed_clamped_to_the_limit(arm, probe):
    node, states = arm
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_velocity_controller/commands')
    assert probe.wait_matched(pub)
    start = len(states)
    before = np.array(states[-1][1].position)
    # Joint 3 is asked 5 rad/s, beyond its 1.19 rad/s limit.
    asked = [0.5, -0.5, 5.0, 0.0]
    probe.spin_for(1.0, every_s=0.05, action=lambda: pub.publish(float_array(probe, asked)))
    moving = velocities(states, start)
    np.testing.assert_allclose(moving[-1], [0.5, -0.5, SPEED[2], 0.0], atol=1e-9)
    after = np.array(states[-1][1].position)
    assert after[0] > before[0] + 0.2 and after[1] < before[1] - 0.2
    assert after[2] > before[2] + 0.5 and after[3] == before[3]
    assert_within_limits(states, start)
    assert node.alive()


def test_position_commands_reach_the_goal_clamped_to_the_joint_limits(arm, probe):
    node, states = arm
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_position_controller/commands')
    assert probe.wait_matched(pub)
    start = len(states)
    # Joints 1 and 2 are asked beyond their limits; joint 1's 2.9 rad take > 1 s at 2.21 rad/s.
    asked = np.array([10.0, -10.0, 0.5, -0.4])
    expected = np.clip(asked, LOW, HIGH)

    def reached():
        return np.allclose(states[-1][1].position, expected, atol=1e-9)

    for _ in range(200):  # republished at 20 Hz, as a position controller's client would
        pub.publish(float_array(probe, asked))
        if probe.spin_until(reached, 0.05):
            break
    assert reached(), (states[-1][1].position, expected)
    assert_within_limits(states, start)
    # The far joint went at its speed limit on the way (it was the binding constraint).
    assert np.isclose(np.abs(velocities(states, start)[:, 0]).max(), SPEED[0])


def test_a_trajectory_is_followed_in_its_time_to_its_goal(arm, probe):
    node, states = arm
    pub = probe.publisher('trajectory_msgs/msg/JointTrajectory',
                          '/arm/joint_trajectory_controller/joint_trajectory')
    assert probe.wait_matched(pub)
    before = np.array(states[-1][1].position)
    goal = before + np.array([0.3, -0.2, 0.25, -0.3])
    # Joint names in another order than joint_states': matched by name.
    order = [3, 1, 0, 2]
    point = probe.message('trajectory_msgs/msg/JointTrajectoryPoint',
                          positions=[float(goal[i]) for i in order],
                          time_from_start=probe.message('builtin_interfaces/msg/Duration',
                                                        sec=1, nanosec=0))
    start = len(states)
    pub.publish(probe.message('trajectory_msgs/msg/JointTrajectory',
                              joint_names=[JOINTS[i] for i in order], points=[point]))
    assert probe.spin_until(lambda: np.allclose(states[-1][1].position, goal, atol=1e-9),
                            10.0), (states[-1][1].position, goal)
    path = positions(states, start)
    # It interpolates over the second rather than jumping: many samples strictly between.
    between = np.all((path - before) * np.sign(goal - before) > 1e-6, axis=1) & \
        np.all((goal - path) * np.sign(goal - before) > 1e-6, axis=1)
    assert between.sum() >= 50, between.sum()
    progress = (path - before) @ (goal - before)
    assert np.all(np.diff(progress) >= -1e-12)
    assert_within_limits(states, start)
    assert node.alive()
