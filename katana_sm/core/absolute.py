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
AS, the absolute strategy: an inverse model from vision to joints.

A SAW layer categorises the hand position ``X_H`` (paper eq. 10-12); the
winner's association ``W_k`` holds a joint configuration learned by LMS (eq.
13-15). To act, the winner for the target gives ``theta_goal`` and each joint
steps toward it.
"""

import dataclasses

from katana_sm.core.config import check_choice, check_range
from katana_sm.core.model import Model
from katana_sm.core.saw import Rows, SAW
import numpy as np


@dataclasses.dataclass(frozen=True)
class ASConfig:
    """
    Parameters of the absolute strategy.

    :param vigilance: recruit when no neuron has activity >= vigilance (eq. 12);
        ``1 - vigilance`` is the mean-L1 granularity in normalised sensor units.
    :param lms_rate: LMS rate of the association (1 = one-shot overwrite).
    :param update: ``every_step`` moves the winner's association toward the current
        posture at every learning step (default, so AS can re-learn with a tool);
        ``recruit_only`` is the paper's literal reading (learned at recruitment only).
    :param deadband: a joint within ``deadband * step`` of its goal does not move.
    :param magnitude: ``fixed`` commands of +-1; ``adaptive`` shrinks the last step
        so a joint lands on its goal (an extension, reported apart).
    """

    vigilance: float = 0.95
    lms_rate: float = 1.0
    update: str = 'every_step'
    deadband: float = 0.5
    magnitude: str = 'fixed'

    def __post_init__(self):
        check_range('vigilance', self.vigilance, 0.0, 1.0)
        check_range('lms_rate', self.lms_rate, 0.0, 1.0, low_open=True)
        check_choice('update', self.update, ('every_step', 'recruit_only'))
        check_range('deadband', self.deadband, 0.0, 10.0)
        check_choice('magnitude', self.magnitude, ('fixed', 'adaptive'))


class AbsoluteStrategy(Model):
    """
    The absolute strategy (AS).

    :param space: the sensorimotor space.
    :param config: an :class:`ASConfig`.
    """

    name = 'AS'
    config_class = ASConfig

    def __init__(self, space, config=None):
        super().__init__(space, config)
        self.saw = SAW(space.n_sensors)
        self._assoc = Rows(space.n_joints)

    @property
    def n_neurons(self):
        return len(self.saw)

    @property
    def associations(self):
        """Learned joint configurations (normalised), shape ``(n_neurons, n)``."""
        return self._assoc.array

    def learn(self, theta, theta_dot, x_hand):
        x_n = self.space.normalise_sensors(x_hand)
        theta_n = self.space.normalise_joints(theta)
        k, activity = self.saw.winner(x_n)
        if k < 0 or activity < self.config.vigilance:
            self.saw.recruit(x_n)
            # eq. 14-15 with a one-shot rate at recruitment
            self._assoc.append(theta_n)
            return
        if self.config.update == 'every_step':
            w = self._assoc.array
            w[k] += self.config.lms_rate * (theta_n - w[k])  # eq. 14

    def goal(self, x_target):
        """Return the joint configuration (world units) AS aims at for a target, or None."""
        k, _ = self.saw.winner(self.space.normalise_sensors(x_target))
        if k < 0:
            return None
        return self.space.denormalise_joints(self._assoc.array[k])

    def encoded(self, x):
        """Return the sensor position the winner for ``x`` encodes (its prototype), world units."""
        k, _ = self.saw.winner(self.space.normalise_sensors(x))
        if k < 0:
            return None
        return self.space.denormalise_sensors(self.saw.prototypes[k])

    def act(self, theta, x_hand, x_target):
        k, _ = self.saw.winner(self.space.normalise_sensors(x_target))
        if k < 0:
            return np.zeros(self.space.n_joints)
        diff = self._assoc.array[k] - self.space.normalise_joints(theta)
        step = self.space.step_normalised
        command = np.where(np.abs(diff) > self.config.deadband * step, np.sign(diff), 0.0)
        if self.config.magnitude == 'adaptive':
            command = command * np.minimum(1.0, np.abs(diff) / step)
        return command

    def _state(self):
        return {'saw': self.saw.prototypes.copy(), 'assoc': self._assoc.array.copy()}

    def _load_state(self, state):
        saw = np.asarray(state['saw'], dtype=float)
        assoc = np.asarray(state['assoc'], dtype=float)
        if saw.ndim != 2 or saw.shape[1] != self.space.n_sensors:
            raise ValueError(f'saw has shape {saw.shape}, expected (k, {self.space.n_sensors})')
        if assoc.shape != (len(saw), self.space.n_joints):
            raise ValueError(f'assoc has shape {assoc.shape}, '
                             f'expected ({len(saw)}, {self.space.n_joints})')
        self.saw.load(saw)
        self._assoc.load(assoc)
