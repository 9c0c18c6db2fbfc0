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
The oracle: DSM's action selection with the body's true Jacobian.

It picks commands exactly as DSM does (each joint -1, 0 or +1, scored by the
predicted distance to the target, the target assumed still), but it predicts
the hand's move from the true Jacobian ``J(theta) * step`` instead of learned
laws. It learns nothing, so it bounds what any learned model can reach with
this action set and step: what it misses is the action set's fault, not the
learning's. Give it the body it drives (with the tool, the arm with the tool).

The selection itself is :func:`katana_sm.core.selection.choose_commands`, the
one DSM and the batched policies of :mod:`katana_sm.core.reaching` use.
"""

import dataclasses

from katana_sm.core.config import check_choice
from katana_sm.core.model import Model
from katana_sm.core.selection import (all_commands, choose_commands, limit_checker,
                                      negative_distance)
import numpy as np


@dataclasses.dataclass(frozen=True)
class OracleConfig:
    """
    Parameters of the oracle (mirror DSM's to compare like with like).

    :param select: ``jointwise`` (default, as DSM) or ``exhaustive``.
    :param respect_limits: never push a joint sitting at a limit further into it.
    :param magnitude: ``fixed`` (+-1 steps, default) or ``adaptive``.
    """

    select: str = 'jointwise'
    respect_limits: bool = False
    magnitude: str = 'fixed'

    def __post_init__(self):
        check_choice('select', self.select, ('jointwise', 'exhaustive'))
        check_choice('magnitude', self.magnitude, ('fixed', 'adaptive'))
        check_choice('respect_limits', self.respect_limits, (True, False))


class Oracle(Model):
    """
    DSM's action selection driven by the true Jacobian of ``body``; learns nothing.

    :param body: the body it drives; it must have ``jacobian(theta)`` (``(m, n)``).
        Assign :attr:`body` to follow a change of body (a tool).
    :param config: an :class:`OracleConfig`.
    :param reward: ``reward(x_pred, x_target)``, default minus the euclidean distance.
    """

    name = 'oracle'
    config_class = OracleConfig

    def __init__(self, body, config=None, reward=None):
        super().__init__(body.space, config)
        self.body = body
        self.reward = reward if reward is not None else negative_distance
        self._combos = all_commands(body.n_joints)

    def learn(self, theta, theta_dot, x_hand):
        """Do nothing: the oracle knows its body."""

    def moves(self, theta):
        """Return the true hand move per unit command of each joint, ``(..., n, m)``."""
        jac = self.body.jacobian(theta)
        return np.swapaxes(jac, -1, -2) * self.body.space.step

    def act(self, theta, x_hand, x_target):
        theta = np.asarray(theta, dtype=float)
        allowed = None
        if self.config.respect_limits:
            allowed = limit_checker(self.space.normalise_joints(theta)[None],
                                    self.space.step_normalised, self.config.select)
        return choose_commands(self.moves(theta)[None], x_hand, x_target, self.config.select,
                               self.reward, allowed, self.config.magnitude, self._combos)[0]
