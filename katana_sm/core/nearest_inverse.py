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
A reference a user would pick instead: a nearest-neighbour inverse model.

It remembers every babbling sample (hand position, posture) and, to reach a
target, moves its joints straight to the posture whose hand was nearest the
target (SciPy's k-d tree finds it), the last step a fraction so it lands there.
Perfect memory, no parameters, never tuned: it sits in the tables beside the
paper's models to say what "a line of code" reaches on the same stream. Its
``n_neurons`` is the number of samples it holds.
"""

import dataclasses

from katana_sm.core.body import step_toward
from katana_sm.core.model import Model
from katana_sm.core.saw import Rows
import numpy as np


@dataclasses.dataclass(frozen=True)
class NearestInverseConfig:
    """The nearest-neighbour inverse model has no parameters."""


class NearestInverse(Model):
    """
    Nearest-neighbour inverse model over every sample seen (a reference, not a strategy).

    :param space: the sensorimotor space.
    :param config: a :class:`NearestInverseConfig`.
    """

    name = 'NN'
    config_class = NearestInverseConfig

    def __init__(self, space, config=None):
        super().__init__(space, config)
        self._hands = Rows(space.n_sensors)
        self._postures = Rows(space.n_joints)
        self._tree = None

    @property
    def n_neurons(self):
        return len(self._hands)

    @property
    def memory(self):
        """Return the remembered ``(hands, postures)``, world units, ``(s, m)`` and ``(s, n)``."""
        return self._hands.array, self._postures.array

    def learn(self, theta, theta_dot, x_hand):
        self._hands.append(np.asarray(x_hand, dtype=float))
        self._postures.append(np.asarray(theta, dtype=float))
        self._tree = None

    def goals(self, x_targets):
        """Return the remembered posture nearest each target's hand, ``(t, n)`` (NaN if empty)."""
        from scipy.spatial import cKDTree

        x_targets = np.atleast_2d(np.asarray(x_targets, dtype=float))
        if not len(self._hands):
            return np.full((len(x_targets), self.space.n_joints), np.nan)
        if self._tree is None:
            self._tree = cKDTree(self._hands.array)
        return self._postures.array[self._tree.query(x_targets)[1]]

    def act(self, theta, x_hand, x_target):
        goal = self.goals(x_target)[0]
        return step_toward(goal, theta, self.space.step)

    def _state(self):
        return {'hands': self._hands.array.copy(), 'postures': self._postures.array.copy()}

    def _load_state(self, state):
        hands = np.asarray(state['hands'], dtype=float)
        postures = np.asarray(state['postures'], dtype=float)
        if hands.ndim != 2 or hands.shape[1] != self.space.n_sensors:
            raise ValueError(f'hands has shape {hands.shape}, '
                             f'expected (s, {self.space.n_sensors})')
        if postures.shape != (len(hands), self.space.n_joints):
            raise ValueError(f'postures has shape {postures.shape}, '
                             f'expected ({len(hands)}, {self.space.n_joints})')
        self._hands.load(hands)
        self._postures.load(postures)
        self._tree = None
