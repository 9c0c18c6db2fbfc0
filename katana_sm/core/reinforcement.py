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
RL, the model-free reinforcement strategy: the lower reference.

Per joint a weight ``W_i`` on a constant input ``e = 1`` (eq. 6); the command is
``theta_dot_i = T(W_i + eta_i)`` with ``eta_i ~ U(-noise, noise)`` and a
three-level threshold ``T`` (eq. 5); after each step
``W_i += lambda * theta_dot_i(t-1) * signal`` (eq. 7), where the signal is
``Delta R(t) = R(t) - R(t-1)`` (eq. 8, default) or the progress ``R(t)`` itself,
and ``R(t) = |X_T(t-1) - X_H(t-1)| - |X_T(t) - X_H(t)|`` (eq. 9, world units).
It learns nothing from babbling and adapts only within a trial.
"""

import dataclasses
import json

from katana_sm.core.config import check_choice, check_range
from katana_sm.core.model import Model
import numpy as np


@dataclasses.dataclass(frozen=True)
class RLConfig:
    """
    Parameters of the reinforcement strategy.

    :param learning_rate: lambda of eq. 7, per world unit of reward.
    :param threshold: tau of the three-level threshold T.
    :param noise: half-width of the uniform exploration noise.
    :param reward: ``delta`` (eq. 8, the paper) or ``progress`` (R itself).
    """

    learning_rate: float = 50.0
    threshold: float = 0.5
    noise: float = 1.0
    reward: str = 'delta'

    def __post_init__(self):
        check_range('learning_rate', self.learning_rate, 0.0)
        check_range('threshold', self.threshold, 0.0)
        check_range('noise', self.noise, 0.0)
        check_choice('reward', self.reward, ('delta', 'progress'))


class ReinforcementStrategy(Model):
    """
    The reinforcement strategy (RL).

    :param space: the sensorimotor space.
    :param config: an :class:`RLConfig`.
    :param rng: a ``numpy.random.Generator``; the only source of randomness.
    """

    name = 'RL'
    config_class = RLConfig

    def __init__(self, space, config=None, rng=None):
        super().__init__(space, config)
        if rng is None:
            rng = np.random.default_rng(0)
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self.rng = rng
        self.reset()

    def reset(self):
        """Start a new trial: the weights and the reward history are cleared."""
        self.weights = np.zeros(self.space.n_joints)
        self._prev_distance = None
        self._prev_progress = None
        self._prev_command = np.zeros(self.space.n_joints)

    def start_trial(self):
        """Start a trial afresh: RL adapts within a trial only."""
        self.reset()

    def learn(self, theta, theta_dot, x_hand):
        """Do nothing: RL does not learn from babbling."""

    def act(self, theta, x_hand, x_target):
        distance = float(np.linalg.norm(np.asarray(x_target, float) - np.asarray(x_hand, float)))
        if self._prev_distance is not None:
            progress = self._prev_distance - distance  # eq. 9
            if self.config.reward == 'progress':
                signal = progress
            else:
                signal = 0.0 if self._prev_progress is None else progress - self._prev_progress
            self.weights = self.weights + self.config.learning_rate * self._prev_command * signal
            self._prev_progress = progress
        self._prev_distance = distance
        noise = self.rng.uniform(-self.config.noise, self.config.noise, self.space.n_joints)
        u = self.weights + noise
        tau = self.config.threshold
        command = np.where(u > tau, 1.0, np.where(u < -tau, -1.0, 0.0))  # eq. 5
        self._prev_command = command
        return command

    def _state(self):
        state = {'weights': self.weights.copy(), 'prev_command': self._prev_command.copy(),
                 'rng': np.array(json.dumps(self.rng.bit_generator.state))}
        if self._prev_distance is not None:
            state['prev_distance'] = np.array(self._prev_distance)
        if self._prev_progress is not None:
            state['prev_progress'] = np.array(self._prev_progress)
        return state

    def _load_state(self, state):
        weights = np.asarray(state['weights'], dtype=float)
        if weights.shape != (self.space.n_joints,):
            raise ValueError(f'weights has shape {weights.shape}, '
                             f'expected ({self.space.n_joints},)')
        self.weights = weights.copy()
        self._prev_command = np.asarray(state['prev_command'], dtype=float).copy()
        self.rng.bit_generator.state = json.loads(str(state['rng']))
        self._prev_distance = float(state['prev_distance']) if 'prev_distance' in state else None
        self._prev_progress = float(state['prev_progress']) if 'prev_progress' in state else None
