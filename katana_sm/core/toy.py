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

"""The paper's 1-DOF toy: one joint moving a point along a 1-D visual field."""

from katana_sm.core.body import Body
from katana_sm.core.config import check_choice
from katana_sm.core.space import SensorimotorSpace
import numpy as np


class ToyArm(Body):
    """
    A 1-DOF arm, ``theta`` in [0, 1], seen at ``x`` in [0, 1].

    ``law='piecewise'`` (default): ``x = 0.5 theta`` for ``theta <= 0.5`` and
    ``x = 0.25 + 1.5 (theta - 0.5)`` above, continuous, slopes 0.5 and 1.5.
    ``law='literal'``: the paper's text, ``x = 1.5 theta`` above 0.5, which jumps
    at 0.5 and saturates at ``x = 1`` from ``theta = 2/3``.

    :param law: ``piecewise`` or ``literal``.
    :param step: joint displacement per step (the paper's delta, 0.01).
    """

    def __init__(self, law='piecewise', step=0.01):
        check_choice('toy.law', law, ('piecewise', 'literal'))
        super().__init__(SensorimotorSpace((0.0,), (1.0,), (0.0,), (1.0,), step,
                                           ('joint',)))
        self.law = law

    def forward(self, theta):
        theta = np.asarray(theta, dtype=float)
        if self.law == 'piecewise':
            x = np.where(theta <= 0.5, 0.5 * theta, 0.25 + 1.5 * (theta - 0.5))
        else:
            x = np.where(theta <= 0.5, 0.5 * theta, 1.5 * theta)
        return np.clip(x, 0.0, 1.0)

    def true_slope(self, theta):
        """Return ``dx/dtheta`` for postures ``(..., 1)`` as ``(...)``; 0 where x saturates."""
        theta = np.asarray(theta, dtype=float)[..., 0]
        slope = np.where(theta <= 0.5, 0.5, 1.5)
        return np.where(self.forward(theta) >= 1.0, 0.0, slope)

    def jacobian(self, theta):
        """Return ``dx/dtheta`` as a ``(..., 1, 1)`` Jacobian."""
        return self.true_slope(theta)[..., None, None]


class SweepBabbling:
    """
    Babbling that sweeps every joint back and forth between its limits.

    It commands +1 until a joint reaches its upper limit, pushes ``dwell`` more
    steps into it (the arm is blocked there, which is how a limit is felt), then
    commands -1 down to the lower limit, and so on.

    :param body: the body being babbled (its limits).
    :param dwell: commands pushed into a limit before turning back.
    """

    def __init__(self, body, dwell=1):
        self.body = body
        self.dwell = int(dwell)
        self._direction = np.ones(body.n_joints)
        self._pushed = np.zeros(body.n_joints, dtype=int)
        self.sweeps = 0

    def command(self, theta):
        """Return the next command for posture ``theta``."""
        theta = np.asarray(theta, dtype=float)
        tol = 1e-9
        at_high = theta >= np.asarray(self.body.space.joint_high) - tol
        at_low = theta <= np.asarray(self.body.space.joint_low) + tol
        at_limit = np.where(self._direction > 0, at_high, at_low)
        for i in np.flatnonzero(at_limit):
            if self._pushed[i] >= self.dwell:
                self._direction[i] = -self._direction[i]
                self._pushed[i] = 0
                self.sweeps += 1 if i == 0 else 0
            else:
                self._pushed[i] += 1
        return self._direction.copy()
