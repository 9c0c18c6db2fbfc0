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
The arm driver's safety logic: limits always clamped, a watchdog that stops the arm.

:class:`ArmDriver` integrates a simple joint-level arm the way ros2_control's
forward controllers drive one, and it is what the ``arm_sim`` node (kinematic
or pybullet backend) runs. It accepts the three command interfaces a real
Katana stack may expose:

- velocities (rad/s), like ``velocity_controllers/JointGroupVelocityController``;
- positions (rad), like ``position_controllers/JointGroupPositionController``;
- a short trajectory of ``(time_from_start_s, positions)`` points, like a
  ``joint_trajectory_controller`` goal, followed by linear interpolation.

Whatever it is sent, joint positions stay within the joint limits and joint
speeds within the speed limits; a non-finite command is refused. When no
command has arrived within ``watchdog_s`` (for a trajectory: after its last
point's time) the arm stops where it is.

``forward_controller=True`` is the other kind of arm: a real one behind
ros2_control's forward command controllers, which hold the last command, clamp
nothing and have no watchdog. Then nothing is clamped (a joint goes past its
limit if told to) and nothing stops the arm but a command; it is there to show
what a controller guarantees by itself. :attr:`ArmDriver.beyond_limits` and
:attr:`ArmDriver.speed_ratio` keep the worst of what it was made to do.
"""

import numpy as np


class CommandError(ValueError):
    """A command was refused; the message says why."""


class ArmDriver:
    """
    A joint-level arm with limits, speed limits and a command watchdog.

    :param joint_low: lower joint limits (rad), shape ``(n,)``.
    :param joint_high: upper joint limits (rad), shape ``(n,)``.
    :param speed_limits: maximum joint speeds (rad/s), shape ``(n,)``.
    :param watchdog_s: the arm stops when no command arrived for this long (s).
    :param initial: the starting posture (rad); the mid-range posture if None.
    :param forward_controller: clamp nothing and keep no watchdog, as a real arm
        behind ros2_control's forward command controllers.
    """

    def __init__(self, joint_low, joint_high, speed_limits, watchdog_s=0.5, initial=None,
                 forward_controller=False):
        self.low = np.asarray(joint_low, dtype=float)
        self.high = np.asarray(joint_high, dtype=float)
        self.speed_limits = np.asarray(speed_limits, dtype=float)
        n = len(self.low)
        if self.high.shape != (n,) or self.speed_limits.shape != (n,):
            raise ValueError('joint_low, joint_high and speed_limits need one entry per joint')
        if not watchdog_s > 0:
            raise ValueError(f'watchdog_s must be positive, got {watchdog_s!r}')
        self.watchdog_s = float(watchdog_s)
        start = 0.5 * (self.low + self.high) if initial is None else initial
        self.positions = np.clip(np.asarray(start, dtype=float), self.low, self.high)
        self.velocities = np.zeros(n)
        self._mode = None
        self._velocity_goal = np.zeros(n)
        self._position_goal = None
        self._trajectory = None
        self._last_command_s = None
        #: True once the watchdog has stopped the arm (cleared by the next command).
        self.stopped_by_watchdog = False
        self.forward_controller = bool(forward_controller)
        #: The furthest any joint went past a limit (rad; only a forward controller can).
        self.beyond_limits = 0.0
        #: The largest joint speed over its speed limit it was made to move at.
        self.speed_ratio = 0.0

    @property
    def n_joints(self):
        return len(self.low)

    def _check(self, values, what):
        values = np.asarray(values, dtype=float)
        if values.shape != (self.n_joints,):
            raise CommandError(f'{what} command has {values.size} values, expected '
                               f'{self.n_joints}')
        if not np.all(np.isfinite(values)):
            raise CommandError(f'{what} command has non-finite values: {values.tolist()}')
        return values

    def _accept(self, now_s, mode):
        self._mode = mode
        self._last_command_s = float(now_s)
        self.stopped_by_watchdog = False

    def command_velocity(self, velocities, now_s):
        """Take joint velocities (rad/s); they are clamped to the speed limits."""
        velocities = self._check(velocities, 'velocity')
        self._velocity_goal = self._clamp_speed(velocities)
        self._accept(now_s, 'velocity')

    def command_position(self, positions, now_s):
        """Take joint positions (rad); they are clamped to the joint limits."""
        self._position_goal = self._clamp_position(self._check(positions, 'position'))
        self._accept(now_s, 'position')

    def command_trajectory(self, times_s, positions, now_s):
        """
        Take a trajectory: positions ``(k, n)`` to reach at ``times_s`` after ``now_s``.

        :raises CommandError: for unsorted or negative times, or bad positions.
        """
        times = np.asarray(times_s, dtype=float).reshape(-1)
        if times.size == 0 or not np.all(np.isfinite(times)) or np.any(times < 0) or \
                np.any(np.diff(times) <= 0):
            raise CommandError(f'trajectory times must be finite, >= 0 and increasing: '
                               f'{times.tolist()}')
        points = np.asarray(positions, dtype=float).reshape(len(times), -1)
        points = np.stack([self._clamp_position(self._check(p, 'trajectory'))
                           for p in points])
        self._trajectory = (float(now_s), self.positions.copy(), times, points)
        self._accept(now_s, 'trajectory')

    def _clamp_speed(self, velocities):
        if self.forward_controller:
            return velocities
        return np.clip(velocities, -self.speed_limits, self.speed_limits)

    def _clamp_position(self, positions):
        if self.forward_controller:
            return positions
        return np.clip(positions, self.low, self.high)

    def _goal_velocity(self, now_s, dt):
        if self._mode == 'velocity':
            return self._velocity_goal
        if self._mode == 'position':
            return (self._position_goal - self.positions) / dt
        if self._mode == 'trajectory':
            start_s, start, times, points = self._trajectory
            t = now_s + dt - start_s
            knots_t = np.concatenate([[0.0], times])
            knots = np.vstack([start, points])
            goal = np.array([np.interp(t, knots_t, knots[:, j]) for j in range(self.n_joints)])
            return (goal - self.positions) / dt
        return np.zeros(self.n_joints)

    def update(self, now_s, dt):
        """
        Advance the arm by ``dt`` seconds, ending at time ``now_s + dt``.

        :return: the new joint positions (rad).
        """
        if not dt > 0:
            raise ValueError(f'dt must be positive, got {dt!r}')
        deadline = self._last_command_s
        if self._mode == 'trajectory':
            # a trajectory runs to its last point without further commands
            deadline = self._trajectory[0] + self._trajectory[2][-1]
        if deadline is not None and now_s - deadline > self.watchdog_s and \
                not self.forward_controller:
            if not self.stopped_by_watchdog:
                self.stopped_by_watchdog = True
            self._mode = None
        velocity = self._clamp_speed(self._goal_velocity(now_s, dt))
        new = self._clamp_position(self.positions + velocity * dt)
        self.speed_ratio = max(self.speed_ratio,
                               float(np.max(np.abs(velocity) / self.speed_limits)))
        self.beyond_limits = max(self.beyond_limits, float(np.max(np.maximum(
            new - self.high, self.low - new))))
        self.velocities = (new - self.positions) / dt
        self.positions = new
        return self.positions.copy()
