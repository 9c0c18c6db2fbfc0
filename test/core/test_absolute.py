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

"""The absolute strategy (AS, the inverse model): recruitment, learning, acting, checkpoints."""

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def test_as_recruits_where_no_neuron_is_vigilant_enough():
    body = ToyArm()
    model = AbsoluteStrategy(body.space, ASConfig(vigilance=0.9))
    for x in (0.0, 0.05, 0.09, 0.11, 0.3):
        model.learn([x], [0.0], [x])
    # 0.05 and 0.09 are within 0.1 of the neuron at 0: only 0.11 and 0.3 recruit
    assert model.n_neurons == 3


def test_as_every_step_update_tracks_a_changed_body_but_recruit_only_does_not():
    body = ToyArm()
    every = AbsoluteStrategy(body.space, ASConfig(vigilance=0.9))
    literal = AbsoluteStrategy(body.space, ASConfig(vigilance=0.9, update='recruit_only'))
    for m in (every, literal):
        m.learn([0.2], [0.0], [0.5])
        m.learn([0.6], [0.0], [0.5])  # same view, new posture (a tool)
    assert every.goal([0.5])[0] == pytest.approx(0.6)
    assert literal.goal([0.5])[0] == pytest.approx(0.2)


def test_as_steps_each_joint_toward_its_goal_and_stops_in_the_dead_band(linear_body):
    model = AbsoluteStrategy(linear_body.space, ASConfig(vigilance=0.99))
    goal = np.array([0.5, -0.5])
    model.learn(goal, np.zeros(2), linear_body.forward(goal))
    target = linear_body.forward(goal)
    assert model.act(np.zeros(2), linear_body.forward(np.zeros(2)), target).tolist() == [1, -1]
    near = goal + np.array([0.004, -0.02])
    assert model.act(near, linear_body.forward(near), target).tolist() == [0, 1]


def test_as_adaptive_magnitude_shrinks_only_the_last_step_onto_the_goal(linear_body):
    model = AbsoluteStrategy(linear_body.space, ASConfig(vigilance=0.99, magnitude='adaptive'))
    goal = np.array([0.5, -0.5])
    model.learn(goal, np.zeros(2), linear_body.forward(goal))
    target = linear_body.forward(goal)
    # Far from the goal a whole step; 0.7 of a step from it, 0.7 of a step.
    assert model.act(np.zeros(2), linear_body.forward(np.zeros(2)), target).tolist() == [1, -1]
    near = goal + np.array([0.007, -0.02])
    np.testing.assert_allclose(model.act(near, linear_body.forward(near), target), [-0.7, 1.0],
                               rtol=1e-9)


def test_as_refuses_a_checkpoint_whose_associations_do_not_fit_its_neurons(linear_body):
    model = AbsoluteStrategy(linear_body.space)
    model.learn(np.zeros(2), np.zeros(2), linear_body.forward(np.zeros(2)))
    state = dict(model.state_dict())
    state['assoc'] = np.zeros((2, 2))  # two associations for one neuron
    with pytest.raises(ValueError, match='assoc has shape'):
        AbsoluteStrategy.from_state_dict(state)


def test_as_without_neurons_does_not_move(linear_body):
    model = AbsoluteStrategy(linear_body.space)
    assert model.act(np.zeros(2), np.zeros(2), np.ones(2)).tolist() == [0, 0]
