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

"""The reinforcement-learning strategy (RL): seeding, the rewarded direction, new trials."""

from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def test_rl_same_seed_same_commands():
    body = ToyArm()
    runs = []
    for _ in range(2):
        model = ReinforcementStrategy(body.space, RLConfig(), rng=np.random.default_rng(7))
        theta, out = np.array([0.5]), []
        for _ in range(100):
            c = model.act(theta, body.forward(theta), [0.9])
            out.append(c[0])
            theta = body.step(theta, c)
        runs.append(out)
    assert runs[0] == runs[1]


def test_rl_reward_toward_target_strengthens_the_rewarded_direction():
    body = ToyArm()
    model = ReinforcementStrategy(body.space, RLConfig(reward='progress', noise=0.0),
                                  rng=np.random.default_rng(0))
    model.weights = np.array([0.6])  # commands +1
    theta = np.array([0.2])
    for _ in range(5):
        theta = body.step(theta, model.act(theta, body.forward(theta), [0.8]))
    assert model.weights[0] > 0.6


@pytest.mark.parametrize('start', ['reset', 'start_trial'])
def test_rl_reset_and_a_new_trial_forget_the_weights_and_the_last_distance(start):
    body = ToyArm()
    model = ReinforcementStrategy(body.space, RLConfig(), rng=np.random.default_rng(0))
    model.act([0.0], [0.0], [0.5])
    model.weights = np.array([3.0])
    getattr(model, start)()
    assert model.weights.tolist() == [0.0]
    # No distance from before: the first act of the trial learns nothing.
    model.act([0.0], [0.4], [0.5])
    assert model.weights.tolist() == [0.0]


def test_rl_requires_a_generator():
    with pytest.raises(TypeError, match='Generator'):
        ReinforcementStrategy(ToyArm().space, rng=np.random.RandomState(0))
