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

"""The vision-in-the-loop protocol: the harness's protocol, physics and a camera in it."""

import json
import os

from katana_sm.core.config import ConfigError
from katana_sm.core.dsm import DynamicSensoryMotor
from katana_sm.core.strategies import STRATEGIES
from katana_sm.experiments import katana, vision_loop
import numpy as np
import pytest

pytest.importorskip('pybullet')
pytest.importorskip('cv2')

pytestmark = pytest.mark.timeout(120)

#: 60 babbling steps, evaluations at 0, 30 and 60 (the tool at 30) of 40 iterations.
TINY = {'steps': 60, 'eval.every': 30, 'eval.iterations': 40, 'eval.stops': 2,
        'tool.at_step': 30}


def tiny(**extra):
    body, vision, loop, harness = vision_loop.split_overrides(dict(TINY, **extra))
    return vision_loop.protocol_config(harness), loop


def test_the_loop_on_the_kinematic_body_with_truth_is_the_harness():
    config, loop = tiny(**{'steps': 300, 'eval.every': 150, 'eval.iterations': 90,
                           'eval.stops': 3, 'tool.at_step': 150})
    reference = katana.run_seed(config, 0)
    mine = vision_loop.run_condition(config, loop, 'kinematic', 'truth', use_harness=False)
    assert [(e['step'], e['tool']) for e in mine['evaluations']] == \
        [(e['step'], e['tool']) for e in reference['evaluations']] == \
        [(0, False), (150, False), (150, True), (300, True)]
    for ours, theirs in zip(mine['evaluations'], reference['evaluations']):
        # The harness's NN reference has no twin in the loop.
        assert ours['neurons'] == {m: theirs['neurons'][m] for m in vision_loop.MODELS}
        # Every model, RL too: each evaluation's RL draws from its trial generator in both.
        for model in vision_loop.MODELS:
            np.testing.assert_allclose(ours['errors'][model], theirs['errors'][model],
                                       atol=1e-12)
    assert reference['evaluations'][1]['neurons']['DSM'] > 0


def test_a_frame_without_the_hand_gives_no_sample_and_breaks_the_models_stream(monkeypatch):
    config, loop = tiny(**{'tool.at_step': 1000, 'eval.iterations': 20})
    real_look = vision_loop.Eyes.look
    calls = {'babble': 0, 'reset': 0}

    def blink(self, target=None):
        hand, seen_target = real_look(self, target)
        if target is None:  # babbling: every third frame loses the hand
            calls['babble'] += 1
            if calls['babble'] % 3 == 0:
                return None, seen_target
        return hand, seen_target

    real_reset = DynamicSensoryMotor.reset
    real_learn = DynamicSensoryMotor.learn
    calls['learn'] = 0
    learned = {}  # learning steps per DSM: the standalone one and COMBINED's

    def counted_reset(self):
        calls['reset'] += 1
        real_reset(self)

    def counted_learn(self, theta, theta_dot, x_hand):
        calls['learn'] += 1
        learned[id(self)] = learned.get(id(self), 0) + 1
        assert x_hand is not None
        real_learn(self, theta, theta_dot, x_hand)

    monkeypatch.setattr(vision_loop.Eyes, 'look', blink)
    monkeypatch.setattr(DynamicSensoryMotor, 'reset', counted_reset)
    monkeypatch.setattr(DynamicSensoryMotor, 'learn', counted_learn)
    result = vision_loop.run_condition(config, loop, 'pybullet', 'camera')
    assert calls['babble'] == 60
    assert result['vision']['skipped_samples'] == 20
    assert sorted(learned.values()) == [40, 40]  # every learning DSM saw every sample
    # DSM's stream is reset at each blink (beyond the resets of its construction).
    assert calls['reset'] >= 20
    assert [e['step'] for e in result['evaluations']] == [0, 30, 60]
    # The tracker really saw the hand: sub-millimetre on the renderer's exact depth.
    assert result['vision']['babble']['hand_error_p90_m'] < 1e-3
    # Three evaluations of every strategy, and the oracle once: it learns nothing.
    assert result['vision']['reach']['frames'] == 3 * len(STRATEGIES) * 20 + 20


def test_reaching_errors_are_measured_with_the_true_hand_whatever_the_camera_saw():
    config, loop = tiny(**{'steps': 30, 'tool.at_step': 1000, 'eval.iterations': 20,
                           'loop.depth_noise_m': 0.002, 'loop.see_target': True})
    result = vision_loop.run_condition(config, loop, 'pybullet', 'camera')
    vision = result['vision']
    assert vision['reach']['hand_error_median_m'] > 2e-4  # the noise is seen...
    for ev in result['evaluations']:
        for model in vision_loop.MODELS:
            errors = ev['errors'][model]
            assert errors.shape == (2,) and np.all(np.isfinite(errors))
            assert np.all(errors < 1.5)  # ... but the errors are true distances


def test_reproduce_writes_tables_curves_and_a_figure_for_every_condition(tmp_path):
    summary, files = vision_loop.reproduce(str(tmp_path), overrides=dict(
        TINY, **{'steps': 20, 'eval.every': 20, 'eval.iterations': 20, 'tool.at_step': 1000}),
        progress=False)
    names = {os.path.basename(f) for f in files}
    assert {'summary.md', 'vision_loop.json', 'vision_loop_curves.csv',
            'vision_loop_errors.png'} <= names
    assert list(summary['conditions']) == ['kinematic/truth', 'pybullet/camera',
                                           'pybullet/truth']
    text = (tmp_path / 'summary.md').read_text()
    assert '| pybullet/camera | DSM |' in text and 'What the camera saw' in text
    stored = json.loads((tmp_path / 'vision_loop.json').read_text())
    assert stored['loop']['see_target'] is False


def test_bad_overrides_name_the_key():
    with pytest.raises(ConfigError, match='loop.width'):
        vision_loop.split_overrides({'loop.width': 2})
    with pytest.raises(ConfigError, match='body'):
        vision_loop.split_overrides({'body': 'mujoco'})
    with pytest.raises(ConfigError, match='loop.colour'):
        vision_loop.split_overrides({'loop.colour': 'red'})
    with pytest.raises(ConfigError, match='eval.protocol'):
        vision_loop.protocol_config(dict(TINY, **{'eval.protocol': 'static'}))
