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

"""The arm driver clamps every command and stops when it hears nothing."""

from katana_sm.core.driver import ArmDriver, CommandError
import numpy as np
import pytest

LOW, HIGH, SPEED = [-1.0, -2.0], [1.0, 2.0], [0.5, 1.0]


def driver(**kw):
    return ArmDriver(LOW, HIGH, SPEED, watchdog_s=0.2, initial=[0.0, 0.0], **kw)


def run(arm, seconds, dt=0.01, start=0.0):
    t = start
    for _ in range(int(round(seconds / dt))):
        arm.update(t, dt)
        t += dt
    return t


def test_velocities_are_clamped_to_the_speed_limits():
    arm = driver()
    arm.command_velocity([10.0, -10.0], 0.0)
    arm.update(0.0, 0.1)
    np.testing.assert_allclose(arm.velocities, [0.5, -1.0])


def test_joints_never_leave_their_limits_whatever_they_are_sent():
    arm = driver()
    t = 0.0
    for _ in range(500):
        arm.command_velocity([0.5, 1.0], t)
        arm.update(t, 0.01)
        t += 0.01
    assert np.all(arm.positions <= HIGH) and np.all(arm.positions >= LOW)
    np.testing.assert_allclose(arm.positions, HIGH)
    for _ in range(1000):
        arm.command_position([5.0, -5.0], t)
        arm.update(t, 0.01)
        t += 0.01
        assert np.all(arm.positions <= HIGH) and np.all(arm.positions >= LOW)
    np.testing.assert_allclose(arm.positions, [1.0, -2.0])


def test_the_watchdog_stops_the_arm_when_commands_stop():
    arm = driver()
    arm.command_velocity([0.1, 0.1], 0.0)
    run(arm, 0.15)
    assert not arm.stopped_by_watchdog and arm.velocities[0] > 0
    moving_until = arm.positions.copy()
    run(arm, 0.5, start=0.15)
    assert arm.stopped_by_watchdog
    assert np.all(arm.velocities == 0)
    assert np.all(arm.positions - moving_until < 0.1 * 0.1)


def test_a_new_command_after_a_watchdog_stop_moves_again():
    arm = driver()
    arm.command_velocity([0.1, 0.0], 0.0)
    run(arm, 1.0)
    assert arm.stopped_by_watchdog
    arm.command_velocity([0.1, 0.0], 1.0)
    arm.update(1.0, 0.01)
    assert arm.velocities[0] == pytest.approx(0.1) and not arm.stopped_by_watchdog


def test_a_position_goal_is_reached_at_no_more_than_the_speed_limit():
    arm = driver()
    t = 0.0
    for _ in range(300):
        arm.command_position([0.5, -1.0], t)
        arm.update(t, 0.01)
        assert np.all(np.abs(arm.velocities) <= np.array(SPEED) + 1e-12)
        t += 0.01
    np.testing.assert_allclose(arm.positions, [0.5, -1.0])


def test_a_trajectory_is_followed_by_interpolation():
    arm = driver()
    arm.command_trajectory([1.0], [[0.2, 0.4]], 0.0)
    t = run(arm, 0.5)
    np.testing.assert_allclose(arm.positions, [0.1, 0.2], atol=1e-9)
    run(arm, 0.6, start=t)  # past its end, without any new command
    np.testing.assert_allclose(arm.positions, [0.2, 0.4], atol=1e-9)
    assert not arm.stopped_by_watchdog


@pytest.mark.parametrize('bad', [[np.nan, 0.0], [0.0], [0.0, 0.0, 0.0], [np.inf, 1.0]])
def test_a_malformed_command_is_refused_and_changes_nothing(bad):
    arm = driver()
    arm.command_velocity([0.1, 0.1], 0.0)
    with pytest.raises(CommandError):
        arm.command_velocity(bad, 0.0)
    arm.update(0.0, 0.1)
    np.testing.assert_allclose(arm.velocities, [0.1, 0.1])


def test_a_trajectory_with_decreasing_times_is_refused():
    with pytest.raises(CommandError, match='increasing'):
        driver().command_trajectory([0.5, 0.2], [[0, 0], [0, 0]], 0.0)
