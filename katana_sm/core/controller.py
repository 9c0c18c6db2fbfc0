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
What a controller node does each cycle, without any middleware, and what it may send.

In the ``babble`` phase (and ``tool``, babbling with the tool on) the controller
forwards the babbling command and its model learns from it; in ``reach`` it
sends the model's own command with learning off. Entering ``reach`` starts a
trial (RL forgets its within-trial weights); the babbling stream resumes after
it, since the arm is put back where babbling left it. The first ``tool`` breaks
the stream (the hand jumps by the tool's length), so the model is reset then. The command, in joint
steps, becomes what the arm's interface takes: velocities (rad/s) for a
forward velocity controller, positions (rad) for a position controller, or a
one-point trajectory for a joint trajectory controller.

Safety lives here as well as in the arm, because a real arm's ros2_control
forward command controllers hold the last command, clamp nothing and have no
watchdog. Whatever the model says and whatever the interface:

- no joint is commanded faster than its speed limit (``speed_limits``, the
  Katana's by default), and a ``step`` too large for the rate is refused at start;
- no joint is pushed past its limit, nor further once it is there: positions are
  clamped to the limits, and a velocity is limited so that the joint stops short
  of its limit even when the arm holds it longer than planned (in real time
  :class:`CommandGuard` allows for the state's age and for a command taking
  effect one period late, during which the arm still runs under the previous
  one; in lock-step the arm moves exactly one period per command);
- when no command has been sent for ``input_timeout_s`` (an input went stale),
  :meth:`ControllerCore.stop_due` says so and :meth:`ControllerCore.stop` gives
  the command that stops the arm (zero velocity, or the current posture held).
"""

import dataclasses
import typing

from katana_sm.core.config import check, check_choice, check_range, ConfigError
from katana_sm.core.katana import SPEED_LIMITS_RAD_S
import numpy as np

PHASES = ('babble', 'reach', 'tool')
INTERFACES = ('velocity', 'position', 'trajectory')
#: The default input timeout, in control periods.
TIMEOUT_PERIODS = 10
#: How many of the last velocities sent the arm may still be running under.
RECENT_COMMANDS = 3


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """
    How a controller turns a command of joint steps into the arm's interface, safely.

    The controller nodes declare these as ``controller.*``.

    :param rate_hz: control rate; a step of ``step`` rad per cycle is
        ``step * rate_hz`` rad/s.
    :param interface: ``velocity`` (default), ``position`` or ``trajectory``.
    :param trajectory_horizon_s: time from start of the single trajectory point;
        a position-only arm (e.g. a JointTrajectoryController at ~7 Hz) needs it
        at least one of its own periods.
    :param learn: learn from babbling (off to freeze a trained model).
    :param speed_limits: the joints' speed limits (rad/s), one per joint; the
        Katana's by default.
    :param input_timeout_s: when no command could be sent for this long (an input
        went stale: joint states, hand, babbling commands or targets), the arm is
        commanded to stop; 0 means ten control periods. At least two periods.
    """

    rate_hz: float = 100.0
    interface: str = 'velocity'
    trajectory_horizon_s: float = 0.15
    learn: bool = True
    speed_limits: typing.Tuple[float, ...] = SPEED_LIMITS_RAD_S
    input_timeout_s: float = 0.0

    def __post_init__(self):
        check_range('rate_hz', self.rate_hz, 0.0, 10_000.0, low_open=True)
        check_choice('interface', self.interface, INTERFACES)
        check_range('trajectory_horizon_s', self.trajectory_horizon_s, 0.0, 60.0,
                    low_open=True)
        check('speed_limits', len(self.speed_limits) > 0, 'needs one limit per joint')
        for limit in self.speed_limits:
            check_range('speed_limits', limit, 0.0, 1e3, low_open=True)
        check_range('input_timeout_s', self.input_timeout_s, 0.0, 3600.0)
        if self.input_timeout_s:
            check('input_timeout_s', self.input_timeout_s >= 2.0 / self.rate_hz,
                  f'must be at least two control periods (2 / rate_hz = '
                  f'{2.0 / self.rate_hz:g} s), or 0 for ten; got {self.input_timeout_s!r}')

    @property
    def period_s(self):
        return 1.0 / self.rate_hz

    @property
    def timeout_s(self):
        """The input timeout in seconds (``input_timeout_s``, or ten periods)."""
        return self.input_timeout_s or TIMEOUT_PERIODS * self.period_s

    @property
    def trajectory_steps(self):
        """Joint steps one trajectory point covers: its horizon in periods, at least one."""
        return max(1.0, self.trajectory_horizon_s * self.rate_hz)

    def nominal_speed(self, step):
        """Return the joint speed (rad/s) a command of one step asks for on this interface."""
        if self.interface == 'trajectory':
            return step * self.trajectory_steps / self.trajectory_horizon_s
        return step * self.rate_hz


def check_speed(step, config, joint_names=None):
    """
    Refuse a ``step`` that the interface would send faster than a joint's speed limit.

    :param step: joint displacement per command step (rad).
    :param config: a :class:`ControllerConfig`.
    :param joint_names: to name the joint; else its index.
    :raises ConfigError: naming ``step`` and ``controller.rate_hz`` (and the horizon for
        a trajectory), with the speed asked and the limit.
    """
    speed = config.nominal_speed(step)
    limits = np.asarray(config.speed_limits, dtype=float)
    slow = int(np.argmin(limits))
    if speed <= limits[slow]:
        return
    name = joint_names[slow] if joint_names is not None else f'joint {slow}'
    if config.interface == 'trajectory':
        asked = (f'step {step:g} rad per period over controller.trajectory_horizon_s '
                 f'{config.trajectory_horizon_s:g} s at controller.rate_hz {config.rate_hz:g}')
    else:
        asked = f'step {step:g} rad x controller.rate_hz {config.rate_hz:g}'
    raise ConfigError('step', f'{asked} = {speed:g} rad/s, above the speed limit of '
                              f'{name} ({limits[slow]:g} rad/s, controller.speed_limits): '
                              'lower step or controller.rate_hz')


class CommandGuard:
    """
    What may be sent to an arm, whatever the model says: within speed and joint limits.

    :param joint_low: lower joint limits (rad), ``(n,)``.
    :param joint_high: upper joint limits (rad), ``(n,)``.
    :param speed_limits: joint speed limits (rad/s), ``(n,)``.
    :param period_s: the control period (s).
    :param realtime: the arm runs on its own clock and holds each command until the
        next, as ros2_control's forward controllers do; a command may take effect a
        period late. Off in lock-step, where the arm moves one period per command.
    """

    def __init__(self, joint_low, joint_high, speed_limits, period_s, realtime=True):
        self.low = np.asarray(joint_low, dtype=float)
        self.high = np.asarray(joint_high, dtype=float)
        self.speed_limits = np.asarray(speed_limits, dtype=float)
        if self.speed_limits.shape != self.low.shape:
            raise ConfigError('speed_limits', f'needs {self.low.size} values, one per joint, '
                                              f'got {self.speed_limits.size}')
        self.period_s = float(period_s)
        self.realtime = bool(realtime)
        #: The last velocity sent (rad/s): what the arm does once it lands.
        self.held = np.zeros_like(self.low)
        # The last velocities sent: while a command is late the arm still runs under
        # one of these (the one before the last, if the last is late too).
        self._recent = [self.held] * RECENT_COMMANDS

    def velocity(self, theta, velocity, state_age_s=0.0):
        """
        Return ``velocity`` (rad/s) within the speed limits, pushing no joint past a limit.

        In lock-step a joint may reach its limit in one period and no further. In real
        time the arm has run on under :attr:`held` since the state was measured
        (``state_age_s``) and may do so one period more if this command lands late, and
        this command may be held one period more if the next one does: the joint stops
        short of its limit in every such case.

        :param theta: the measured joint positions (rad).
        :param state_age_s: how old ``theta`` is (s; real time only).
        """
        theta = np.asarray(theta, dtype=float)
        v = np.clip(np.asarray(velocity, dtype=float), -self.speed_limits, self.speed_limits)
        dt = self.period_s
        if self.realtime:
            ahead = max(0.0, float(state_age_s)) + dt
            recent = np.stack(self._recent)
            room_up = self.high - theta - np.maximum(recent.max(axis=0), 0.0) * ahead
            room_down = theta - self.low + np.minimum(recent.min(axis=0), 0.0) * ahead
            horizon = 2.0 * dt
        else:
            room_up, room_down, horizon = self.high - theta, theta - self.low, dt
        v = np.clip(v, -np.maximum(room_down, 0.0) / horizon, np.maximum(room_up, 0.0) / horizon)
        self._remember(v)
        return v

    def _remember(self, velocity):
        self.held = velocity
        self._recent = self._recent[1:] + [velocity]

    def position(self, theta, goal, horizon_s):
        """
        Return ``goal`` (rad) within the joint limits, at most a speed limit's reach away.

        :param horizon_s: the time the arm has to reach it (a period, or a trajectory's).
        """
        theta = np.asarray(theta, dtype=float)
        reach = self.speed_limits * float(horizon_s)
        goal = np.clip(np.asarray(goal, dtype=float), theta - reach, theta + reach)
        return np.clip(goal, self.low, self.high)

    def stop_velocity(self):
        """Return the zero velocity (the arm may run on under the last ones until it lands)."""
        stop = np.zeros_like(self.low)
        self._remember(stop)
        return stop.copy()


class ControllerCore:
    """
    One arm's controller logic around a model.

    :param model: any :class:`katana_sm.core.model.Model`.
    :param config: a :class:`ControllerConfig`.
    :param realtime: the arm runs on its own clock (see :class:`CommandGuard`).
    :param joint_names: joint names, for error messages.
    :param explorer: an exploration of the model's own (e.g. a
        :class:`~katana_sm.core.babbling.GoalBabbling` on its ``act``) that replaces the
        babbling commands while babbling, which then only pace the cycles; None: the
        babbling commands are forwarded (the paper's).
    :param tool_body: the body the explorer draws its goals on once the tool is taken.
    :raises ConfigError: for speed limits of the wrong length, or a step that the
        interface would send faster than a speed limit.
    """

    def __init__(self, model, config=None, realtime=True, joint_names=None, explorer=None,
                 tool_body=None):
        self.model = model
        self.explorer = explorer
        self.tool_body = tool_body
        self.config = config if config is not None else ControllerConfig()
        space = model.space
        self.guard = CommandGuard(space.joint_low, space.joint_high, self.config.speed_limits,
                                  self.config.period_s, realtime)
        check_speed(space.step, self.config, joint_names)
        self.phase = None
        self.tool_on = False
        self.steps = {'babble': 0, 'reach': 0, 'tool': 0}
        self._sent_s = None
        self._moving = False

    def set_phase(self, phase):
        """Enter ``phase``; entering ``reach`` starts a trial."""
        check_choice('phase', phase, PHASES)
        if phase == 'reach' and self.phase != 'reach':
            self.model.start_trial()
        if phase == 'tool' and not self.tool_on:
            # The hand jumps when the tool is taken: the sample stream is broken.
            self.tool_on = True
            self.model.reset()
            if self.explorer is not None and self.tool_body is not None:
                self.explorer.body = self.tool_body
        self.phase = phase

    def step(self, theta, x_hand, x_target=None, babble=None):
        """
        Decide this cycle's command in joint steps, learning if babbling.

        :param theta: joint positions (rad), ``(n,)``.
        :param x_hand: hand position (m), ``(m,)``.
        :param x_target: target position, needed in ``reach``.
        :param babble: the babbling command in joint steps, needed in ``babble``/``tool``.
        :return: the command, ``(n,)`` in [-1, 1], or None when an input is missing.
        """
        if self.phase is None:
            return None
        if self.phase == 'reach':
            if x_target is None:
                return None
            command = np.asarray(self.model.act(theta, x_hand, x_target), dtype=float)
        else:
            if babble is None:
                return None
            if self.explorer is not None:
                babble = self.explorer.command(theta, x_hand)
            command = np.clip(np.asarray(babble, dtype=float), -1.0, 1.0)
            if self.config.learn:
                self.model.learn(theta, command, x_hand)
        self.steps[self.phase] += 1
        return command

    # -- what the arm is sent ------------------------------------------------------------

    def to_velocity(self, theta, command, state_age_s=0.0):
        """Return the joint velocities (rad/s) for a command of joint steps, guarded."""
        wanted = np.asarray(command, dtype=float) * self.model.space.step * self.config.rate_hz
        return self.guard.velocity(theta, wanted, state_age_s)

    def to_position(self, theta, command):
        """Return the joint positions (rad) one step ahead, guarded."""
        goal = np.asarray(theta, dtype=float) + np.asarray(command) * self.model.space.step
        return self.guard.position(theta, goal, self.config.period_s)

    def to_trajectory(self, theta, command):
        """Return ``(goal, horizon_s)``: a trajectory point's positions (rad), guarded."""
        horizon = self.config.trajectory_horizon_s
        goal = np.asarray(theta, dtype=float) + (np.asarray(command) * self.model.space.step *
                                                 self.config.trajectory_steps)
        return self.guard.position(theta, goal, horizon), horizon

    def stop(self, theta=None):
        """
        Return the command that stops the arm on this interface, or None.

        Zero velocity; for a position or trajectory interface, ``theta`` held (within the
        limits), None if no posture is known.
        """
        if self.config.interface == 'velocity':
            return self.guard.stop_velocity()
        if theta is None:
            return None
        return self.guard.position(theta, theta, self.config.period_s)

    # -- stale inputs ----------------------------------------------------------------------

    def sent(self, now_s, stop=False):
        """Note that a command (``stop``: the stop) was sent at ``now_s``."""
        self._sent_s = float(now_s)
        self._moving = not stop

    @property
    def has_sent(self):
        """Whether this controller ever sent the arm a command."""
        return self._sent_s is not None

    @property
    def moving(self):
        """Whether the last command sent was not a stop."""
        return self._moving

    def stop_due(self, now_s):
        """Return whether the arm must be stopped: no command for the input timeout."""
        return self._moving and float(now_s) - self._sent_s > self.config.timeout_s
