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

"""The harness's goal babblers sweep through their configuration, whichever strategy."""

from katana_sm.experiments import katana
import numpy as np
import pytest

TINY = {'steps': 400, 'eval.every': 400, 'tool.at_step': 10 ** 9,
        'babble.goal_every': 60}


def _final_state(name, **babble):
    overrides = dict(TINY, **{f'babble.{k}': v for k, v in babble.items()})
    config = katana.make_config(overrides, profile='best')
    out = katana._babble_stream(config, config.seed, name, (name,))
    return out['snapshots'][False][-1][name].state_dict()


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and np.array_equal(a, b)
    return a == b


@pytest.mark.parametrize('name', ['DSM', 'COMBINED'])
def test_every_goal_babbler_of_the_harness_sweeps_when_its_configuration_says(name):
    plain = _final_state(name)
    assert _same(plain, _final_state(name))  # the stream is deterministic
    assert not _same(plain, _final_state(name, sweep_share=0.5))
    # Off, the other sweep parameters change nothing.
    assert _same(plain, _final_state(name, sweep_walk=5, sweep_noise=0.9))
