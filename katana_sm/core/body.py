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
Bodies: what a command does to the joints and where the hand ends up.

A body has a :class:`~katana_sm.core.space.SensorimotorSpace` (joint limits,
sensor box, step size), a forward model ``forward(theta) -> x`` (world units,
vectorised over leading axes) and ``step(theta, command)``, which applies a
command of joint steps in [-1, 1] and clamps to the joint limits, whatever it
is sent.
"""

import numpy as np


class Body:
    """
    Base class of the bodies.

    :param space: the body's sensorimotor space.
    """

    def __init__(self, space):
        self.space = space

    @property
    def n_joints(self):
        return self.space.n_joints

    def forward(self, theta):
        """Return the hand position for joints ``theta`` (``(..., n)`` -> ``(..., m)``)."""
        raise NotImplementedError

    def clamp(self, theta):
        """Clamp joint positions to the joint limits."""
        # The space's arrays, made once (``step`` is hot). np.clip itself: minimum and
        # maximum would lose the sign of a -0.0 at a limit of 0.
        return np.clip(theta, self.space.joint_low_array, self.space.joint_high_array)

    def step(self, theta, command):
        """
        Apply one command and return the new joint positions.

        Each joint moves by ``clip(command_i, -1, 1) * step``; non-finite entries
        count as 0 and the result is clamped to the joint limits.
        """
        command = np.asarray(command, dtype=float)
        # Commands are nearly always finite: checking is cheaper than nan_to_num.
        if not np.isfinite(command).all():
            command = np.nan_to_num(command, nan=0.0, posinf=0.0, neginf=0.0)
        # np.clip's values, cheaper (they differ only at a bound of 0, -0.0 kept or not).
        command = np.minimum(np.maximum(command, -1.0), 1.0)
        return self.clamp(np.asarray(theta, dtype=float) + command * self.space.step)

    def mid_posture(self):
        """Return the mid-range posture, shape ``(n,)``."""
        return 0.5 * (np.asarray(self.space.joint_low) + np.asarray(self.space.joint_high))


def step_toward(goal, theta, step):
    """
    Return the command that moves each joint straight toward ``goal``, one step at most.

    :param goal: goal postures (world units), ``(..., n)``; NaN: keep still.
    :param theta: current postures, ``(..., n)``.
    :param step: joint displacement of a command of 1.
    :return: commands in [-1, 1], the last step toward the goal a fraction.
    """
    command = (np.asarray(goal) - np.asarray(theta)) / step
    if not np.isfinite(command).all():  # cheaper than nan_to_num when nothing to replace
        command = np.nan_to_num(command)
    return np.minimum(np.maximum(command, -1.0), 1.0)  # np.clip's values at bounds of +-1
