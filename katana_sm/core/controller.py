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
What a controller node does each cycle, without any middleware.

In the ``babble`` phase (and ``tool``, babbling with the tool on) the controller
forwards the babbling command and its model learns from it; in ``reach`` it
sends the model's own command with learning off. Entering ``reach`` starts a
trial (RL forgets its within-trial weights); the babbling stream resumes after
it, since the arm is put back where babbling left it. The first ``tool`` breaks
the stream (the hand jumps by the tool's length), so the model is reset then. The command, in joint
steps, becomes what the arm's interface takes: velocities (rad/s) for a
forward velocity controller, positions (rad) for a position controller, or a
one-point trajectory for a joint trajectory controller.
"""

import dataclasses

from katana_sm.core.config import check_choice, check_range
import numpy as np

PHASES = ('babble', 'reach', 'tool')
INTERFACES = ('velocity', 'position', 'trajectory')


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """
    How a controller turns a command of joint steps into the arm's interface.

    :param rate_hz: control rate; a step of ``step`` rad per cycle is
        ``step * rate_hz`` rad/s.
    :param interface: ``velocity`` (default), ``position`` or ``trajectory``.
    :param trajectory_horizon_s: time from start of the single trajectory point;
        a position-only arm (e.g. a JointTrajectoryController at ~7 Hz) needs it
        at least one of its own periods.
    :param learn: learn from babbling (off to freeze a trained model).
    """

    rate_hz: float = 100.0
    interface: str = 'velocity'
    trajectory_horizon_s: float = 0.15
    learn: bool = True

    def __post_init__(self):
        check_range('rate_hz', self.rate_hz, 0.0, 10_000.0, low_open=True)
        check_choice('interface', self.interface, INTERFACES)
        check_range('trajectory_horizon_s', self.trajectory_horizon_s, 0.0, 60.0,
                    low_open=True)


class ControllerCore:
    """
    One arm's controller logic around a model.

    :param model: any :class:`katana_sm.core.model.Model`.
    :param config: a :class:`ControllerConfig`.
    """

    def __init__(self, model, config=None):
        self.model = model
        self.config = config if config is not None else ControllerConfig()
        self.phase = None
        self.tool_on = False
        self.steps = {'babble': 0, 'reach': 0, 'tool': 0}

    def set_phase(self, phase):
        """Enter ``phase``; entering ``reach`` starts a trial."""
        check_choice('phase', phase, PHASES)
        if phase == 'reach' and self.phase != 'reach':
            self.model.start_trial()
        if phase == 'tool' and not self.tool_on:
            # The hand jumps when the tool is taken: the sample stream is broken.
            self.tool_on = True
            self.model.reset()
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
            command = np.clip(np.asarray(babble, dtype=float), -1.0, 1.0)
            if self.config.learn:
                self.model.learn(theta, command, x_hand)
        self.steps[self.phase] += 1
        return command

    def to_velocity(self, command):
        """Return the joint velocities (rad/s) for a command of joint steps."""
        return np.asarray(command, dtype=float) * self.model.space.step * self.config.rate_hz

    def to_position(self, theta, command):
        """Return the joint positions (rad) one step ahead, within the joint limits."""
        goal = np.asarray(theta, dtype=float) + np.asarray(command) * self.model.space.step
        return np.clip(goal, self.model.space.joint_low, self.model.space.joint_high)
