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

"""The controller's cycle: forward and learn when babbling, act when reaching."""

from katana_sm.core.config import ConfigError
from katana_sm.core.controller import ControllerConfig, ControllerCore
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def core(**kw):
    body = ToyArm()
    return body, ControllerCore(DynamicSensoryMotor(body.space, DSMConfig(vigilance=0.01)),
                                ControllerConfig(**kw))


def test_babbling_commands_are_forwarded_and_learned_from():
    body, ctl = core()
    ctl.set_phase('babble')
    theta = np.array([0.2])
    for _ in range(5):
        out = ctl.step(theta, body.forward(theta), babble=[1.0])
        assert out.tolist() == [1.0]
        theta = body.step(theta, out)
    assert ctl.model.n_neurons >= 1


def test_reaching_uses_the_model_and_does_not_learn():
    body, ctl = core()
    ctl.set_phase('babble')
    theta = np.array([0.2])
    for _ in range(30):
        theta = body.step(theta, ctl.step(theta, body.forward(theta), babble=[1.0]))
    n = ctl.model.n_neurons
    ctl.set_phase('reach')
    out = ctl.step(theta, body.forward(theta), x_target=[0.01])
    assert out.tolist() == [-1.0]
    assert ctl.model.n_neurons == n


def test_a_cycle_without_its_input_sends_nothing():
    body, ctl = core()
    assert ctl.step([0.5], [0.25], babble=[1.0]) is None  # no phase yet
    ctl.set_phase('reach')
    assert ctl.step([0.5], [0.25]) is None
    ctl.set_phase('babble')
    assert ctl.step([0.5], [0.25], x_target=[0.3]) is None


def test_commands_convert_to_the_three_interfaces():
    body, ctl = core(rate_hz=50.0)
    assert ctl.to_velocity([1.0]).tolist() == pytest.approx([0.5])
    assert ctl.to_position([0.995], [1.0]).tolist() == [1.0]


def test_bad_controller_parameters_name_the_key():
    with pytest.raises(ConfigError, match="'interface'"):
        ControllerConfig(interface='torque')
    with pytest.raises(ConfigError, match="'phase'"):
        core()[1].set_phase('sleep')


def test_taking_the_tool_breaks_the_stream_but_an_evaluation_does_not():
    body, ctl = core()
    ctl.set_phase('babble')
    ctl.step([0.2], body.forward([0.2]), babble=[1.0])
    ctl.set_phase('reach')
    ctl.set_phase('babble')
    assert ctl.model._prev is not None
    ctl.set_phase('tool')
    assert ctl.model._prev is None and ctl.tool_on
