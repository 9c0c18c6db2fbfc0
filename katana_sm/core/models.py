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

"""The three strategies (and the reference) by name, and one way to build any of them."""

import types

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.nearest_inverse import NearestInverse
from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig

#: Model classes by the name stored in checkpoints (read-only).
MODEL_CLASSES = types.MappingProxyType({
    AbsoluteStrategy.name: AbsoluteStrategy,
    DynamicSensoryMotor.name: DynamicSensoryMotor,
    ReinforcementStrategy.name: ReinforcementStrategy,
    NearestInverse.name: NearestInverse,
})

__all__ = ['AbsoluteStrategy', 'ASConfig', 'DSMConfig', 'DynamicSensoryMotor',
           'MODEL_CLASSES', 'NearestInverse', 'ReinforcementStrategy', 'RLConfig',
           'build_model']


def build_model(name, space, config=None, rng=None):
    """
    Build the model called ``name`` (``AS``, ``DSM``, ``RL`` or the reference ``NN``).

    :param rng: a ``numpy.random.Generator``; required by RL, ignored by the others.
    """
    if name not in MODEL_CLASSES:
        raise ValueError(f'unknown model {name!r}; known: {", ".join(MODEL_CLASSES)}')
    cls = MODEL_CLASSES[name]
    if cls is ReinforcementStrategy:
        return cls(space, config, rng=rng)
    return cls(space, config)
