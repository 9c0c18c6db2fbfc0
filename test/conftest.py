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

"""Shared fixtures: small bodies with known kinematics."""

from katana_sm.core.body import Body
from katana_sm.core.space import SensorimotorSpace
import numpy as np
import pytest


class LinearBody(Body):
    """A 2-joint body whose hand is ``x = A theta`` (a constant Jacobian)."""

    def __init__(self, matrix=((1.0, 0.5), (-0.3, 1.0)), step=0.01):
        self.matrix = np.asarray(matrix, dtype=float)
        super().__init__(SensorimotorSpace((-1.0, -1.0), (1.0, 1.0), (-2.0, -2.0), (2.0, 2.0),
                                           step, ('j1', 'j2')))

    def forward(self, theta):
        return np.asarray(theta, dtype=float) @ self.matrix.T

    def jacobian(self, theta):
        return np.broadcast_to(self.matrix, np.shape(theta)[:-1] + self.matrix.shape)


@pytest.fixture
def linear_body():
    return LinearBody()
