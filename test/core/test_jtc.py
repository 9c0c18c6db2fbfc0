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

"""A JointTrajectoryController's rules, words and following, as the emulation has them."""

import math
from types import SimpleNamespace

from katana_sm.core.jtc import OWN_RULE, TrajectoryFollower, TrajectoryRefused, validate
import numpy as np
import pytest

JOINTS = ('a', 'b', 'c')


def duration(seconds):
    whole = math.floor(seconds)
    return SimpleNamespace(sec=int(whole), nanosec=int(round((seconds - whole) * 1e9)))


def point(positions, t, velocities=(), accelerations=(), effort=()):
    return SimpleNamespace(positions=list(positions), velocities=list(velocities),
                           accelerations=list(accelerations), effort=list(effort),
                           time_from_start=duration(t))


def trajectory(names, points, stamp=0.0):
    return SimpleNamespace(joint_names=list(names), points=list(points),
                           header=SimpleNamespace(stamp=duration(stamp)))


def refused(msg, now_s=100.0, **kw):
    with pytest.raises(TrajectoryRefused) as err:
        validate(msg, JOINTS, now_s, **kw)
    return str(err.value)


# -- validation, rule by rule --------------------------------------------------------------


def test_a_trajectory_not_naming_every_joint_is_refused_in_the_controllers_words():
    words = refused(trajectory(JOINTS[:2], [point([0, 0], 1.0)]))
    assert words == "Joints on incoming trajectory don't match the controller joints."


def test_partial_goals_pass_when_allowed_and_hold_the_joint_left_out():
    msg = trajectory(['c', 'a'], [point([0.3, 0.1], 1.0)])
    traj = validate(msg, JOINTS, 0.0, allow_partial_joints_goal=True)
    assert np.isnan(traj.positions[0, 1])
    follower = TrajectoryFollower([1.0, 2.0, 3.0])
    follower.accept(traj)
    follower.update(0.0, 0.5, [1.0, 2.0, 3.0], [0.0] * 3)
    np.testing.assert_allclose(follower.update(1.0, 0.5, follower.command, [0.0] * 3),
                               [0.1, 2.0, 0.3], rtol=0, atol=1e-12)


def test_empty_names_and_empty_points_are_refused():
    assert refused(trajectory([], [point([], 1.0)]), allow_partial_joints_goal=True) == \
        'Empty joint names on incoming trajectory.'
    assert refused(trajectory(JOINTS, [])) == 'Empty trajectory received.'


def test_an_unknown_joint_is_refused_by_name():
    words = refused(trajectory(['a', 'b', 'wrist'], [point([0, 0, 0], 1.0)]))
    assert words == "Incoming joint wrist doesn't match the controller's joints."


def test_a_moving_last_point_is_refused_only_where_the_controller_says_so():
    msg = trajectory(JOINTS, [point([0, 0, 0], 1.0, velocities=[0.0, 0.2, 0.0])])
    validate(msg, JOINTS, 0.0)
    words = refused(msg, allow_nonzero_velocity_at_trajectory_end=False)
    assert words == 'Velocity of last trajectory point of joint b is not zero: 0.200000000000000'


def test_a_stamped_trajectory_that_ends_in_the_past_is_refused():
    msg = trajectory(JOINTS, [point([0, 0, 0], 1.0)], stamp=90.0)
    assert refused(msg, now_s=100.0) == ('Received trajectory with non-zero start time '
                                         '(90.000000) that ends in the past (91.000000)')
    assert validate(msg, JOINTS, 90.5).start_s == 90.0
    assert validate(trajectory(JOINTS, [point([0, 0, 0], 1.0)]), JOINTS, 1e9).start_s is None


def test_times_must_increase_strictly():
    msg = trajectory(JOINTS, [point([0, 0, 0], 1.0), point([1, 1, 1], 1.0)])
    assert refused(msg) == ('Time between points 0 and 1 is not strictly increasing, it is '
                            '1.000000 and 1.000000 respectively')


@pytest.mark.parametrize('field, fill', [('positions', []), ('positions', [0, 0]),
                                         ('velocities', [0, 0]),
                                         ('accelerations', [0, 0, 0, 0])])
def test_every_point_has_as_many_values_as_names(field, fill):
    good = point([0, 0, 0], 1.0)
    bad = point([1, 1, 1], 2.0)
    setattr(bad, field, list(fill))
    words = refused(trajectory(JOINTS, [good, bad]))
    assert words == f'Mismatch between joint_names size (3) and {field} ({len(fill)}) at point #1.'


def test_efforts_are_refused_by_a_position_controller():
    words = refused(trajectory(JOINTS, [point([0, 0, 0], 1.0, effort=[1, 1, 1])]))
    assert words == ('Trajectories with effort fields are only supported for controllers '
                     "using the 'effort' command interface.")


def test_the_emulations_own_rules_say_so():
    words = refused(trajectory(JOINTS, [point([0, math.nan, 0], 1.0)]))
    assert words == OWN_RULE + 'non-finite positions at point #0'
    words = refused(trajectory(['a', 'b', 'a'], [point([0, 0, 0], 1.0)]))
    assert words == OWN_RULE + 'joint a named twice'


def test_the_rules_apply_in_the_controllers_order():
    # Too few names and an unknown one: the count is what the controller says first.
    assert refused(trajectory(['a', 'x'], [])).startswith('Joints on incoming')
    assert refused(trajectory(['a', 'b', 'x'], [])) == 'Empty trajectory received.'


# -- following -----------------------------------------------------------------------------


def follow(follower, times, period=0.1, positions=None):
    """Run updates at ``times``; the arm is where the last command took it."""
    out = []
    for t in times:
        current = follower.command if positions is None else positions
        out.append(follower.update(t, period, current, np.zeros(len(current))))
    return np.array(out)


def test_a_trajectory_is_interpolated_from_where_the_arm_is_to_each_point_by_its_time():
    follower = TrajectoryFollower([0.0, 0.0, 0.0])
    follower.accept(validate(trajectory(['c', 'b', 'a'], [point([3.0, 2.0, 1.0], 1.0),
                                                          point([0.0, 0.0, 0.0], 3.0)]),
                             JOINTS, 10.0))
    times = 10.0 + 0.1 * np.arange(40)
    commands = follow(follower, times)
    # Each update commands where the trajectory is one period later.
    ahead = times + 0.1 - 10.0
    first = np.minimum(ahead, 1.0)[:, None] * [1.0, 2.0, 3.0]
    second = np.clip((3.0 - ahead) / 2.0, 0.0, 1.0)[:, None] * [1.0, 2.0, 3.0]
    expected = np.where(ahead[:, None] <= 1.0, first, second)
    np.testing.assert_allclose(commands, expected, rtol=0, atol=1e-12)
    # Held at the end.
    np.testing.assert_allclose(commands[-10:], 0.0, atol=1e-12)
    assert follower.active


def test_a_new_trajectory_replaces_the_old_from_where_the_arm_is_then():
    follower = TrajectoryFollower([0.0, 0.0, 0.0])
    follower.accept(validate(trajectory(JOINTS, [point([4.0, 0, 0], 4.0)]), JOINTS, 0.0))
    follow(follower, [0.0, 0.1, 0.2, 0.3, 0.4])
    where = follower.command.copy()
    np.testing.assert_allclose(where, [0.5, 0, 0], atol=1e-12)
    follower.accept(validate(trajectory(JOINTS, [point([-1.0, 1.0, 0], 1.0)]), JOINTS, 0.45))
    commands = follow(follower, [0.5, 0.6, 1.4, 1.5, 2.0])
    np.testing.assert_allclose(commands[0], where + 0.1 * (np.array([-1, 1, 0]) - where),
                               atol=1e-12)
    np.testing.assert_allclose(commands[-3:], [[-1.0, 1.0, 0.0]] * 3, atol=1e-12)


def test_the_first_segment_starts_from_the_measured_posture_not_the_last_command():
    follower = TrajectoryFollower([0.0, 0.0, 0.0])
    follower.accept(validate(trajectory(JOINTS, [point([1.0, 1.0, 1.0], 1.0)]), JOINTS, 0.0))
    # The arm lags behind: it is at 0.5 where the command said 0.
    command = follower.update(0.0, 0.5, np.full(3, 0.5), np.zeros(3))
    np.testing.assert_allclose(command, [0.75] * 3, atol=1e-12)


def test_with_velocities_at_both_ends_the_path_is_the_cubic_through_them():
    follower = TrajectoryFollower([0.0])
    msg = trajectory(['a'], [point([1.0], 2.0, velocities=[0.0])])
    follower.accept(validate(msg, ('a',), 0.0))
    # From rest to rest over 2 s: the smooth step 3 s^2 - 2 s^3.
    out = [follower.update(t, 0.25, follower.command, [0.0])[0] for t in (0.0, 0.25, 0.75)]
    s = np.array([0.25, 0.5, 1.0]) / 2.0
    np.testing.assert_allclose(out, 3 * s ** 2 - 2 * s ** 3, rtol=0, atol=1e-12)


def test_a_stamped_trajectory_counts_its_times_from_its_stamp():
    follower = TrajectoryFollower([0.0])
    follower.accept(validate(trajectory(['a'], [point([1.0], 1.0)], stamp=5.0), ('a',), 4.0))
    # Sampled first at 4.5, it reaches its point at 5 + 1 = 6 s, not 5.5 s.
    np.testing.assert_allclose(follower.update(4.5, 0.5, [0.0], [0.0]), [1.0 / 3.0],
                               atol=1e-12)
    np.testing.assert_allclose(follower.update(5.5, 0.5, follower.command, [0.0]), [1.0],
                               atol=1e-12)


def test_without_a_trajectory_it_holds_and_hold_drops_one():
    follower = TrajectoryFollower([0.2, 0.3, 0.4])
    np.testing.assert_array_equal(follow(follower, [0.0, 1.0])[-1], [0.2, 0.3, 0.4])
    follower.accept(validate(trajectory(JOINTS, [point([1, 1, 1], 1.0)]), JOINTS, 0.0))
    follower.hold([0.5, 0.5, 0.5])
    assert not follower.active
    np.testing.assert_array_equal(follow(follower, [2.0, 3.0])[-1], [0.5] * 3)
