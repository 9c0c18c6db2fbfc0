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

"""The models' registry: each name builds its class with the space and config given."""

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.models import build_model
from katana_sm.core.nearest_inverse import NearestInverse
from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def test_build_model_builds_each_name_s_class_with_the_space_and_config_given():
    space = ToyArm().space
    for name, cls, config in (('AS', AbsoluteStrategy, ASConfig(vigilance=0.123)),
                              ('DSM', DynamicSensoryMotor, DSMConfig(vigilance=0.123)),
                              ('RL', ReinforcementStrategy, RLConfig(threshold=0.123))):
        model = build_model(name, space, config, rng=np.random.default_rng(0))
        assert type(model) is cls, name
        assert model.space is space and model.config == config, name
    assert type(build_model('NN', space)) is NearestInverse
    with pytest.raises(ValueError, match='unknown model'):
        build_model('SVM', space)
