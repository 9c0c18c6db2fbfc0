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

"""The nearest-sample inverse model: it remembers every sample and goes to the nearest."""

from katana_sm.core.nearest_inverse import NearestInverse
import numpy as np


def test_nearest_inverse_remembers_every_sample_and_goes_to_the_nearest_posture(linear_body):
    model = NearestInverse(linear_body.space)
    for theta in ([0.1, 0.2], [-0.4, 0.3], [0.3, -0.3]):
        model.learn(np.array(theta), np.zeros(2), linear_body.forward(np.array(theta)))
    assert model.n_neurons == 3
    target = linear_body.forward(np.array([-0.39, 0.31]))
    np.testing.assert_allclose(model.goals(target)[0], [-0.4, 0.3])
    theta = linear_body.mid_posture()
    command = model.act(theta, linear_body.forward(theta), target)
    np.testing.assert_allclose(command, np.clip((np.array([-0.4, 0.3]) - theta)
                                                / linear_body.space.step, -1, 1))
    again = NearestInverse.from_state_dict(model.state_dict())
    np.testing.assert_array_equal(again.goals(target), model.goals(target))
