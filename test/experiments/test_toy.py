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

"""SPEC's 1-DOF claims after the default babbling, and the reproduce command."""

import json

from katana_sm import cli
from katana_sm.core.config import override
from katana_sm.experiments import toy
import numpy as np
import pytest


@pytest.fixture(scope='module')
def default_run():
    config = toy.ToyExperimentConfig()
    result = toy.run(config)
    return config, result, toy.summary(result, config)


def test_dsm_first_recruits_when_x_reaches_the_threshold(default_run):
    _, _, summary = default_run
    assert summary['models']['DSM']['first_recruit_x'] == pytest.approx(0.1, abs=0.01)


def test_dsm_recruits_a_handful_of_neurons(default_run):
    _, _, summary = default_run
    assert 3 <= summary['models']['DSM']['neurons'] <= 12


def test_dsm_count_changes_far_less_across_thresholds_than_as_count(default_run):
    _, result, _ = default_run
    dsm = list(result['counts']['DSM'].values())
    as_ = list(result['counts']['AS'].values())
    assert max(dsm) - min(dsm) <= (max(as_) - min(as_)) / 2
    assert max(dsm) <= 12


def test_dsm_learns_the_two_slopes(default_run):
    _, _, summary = default_run
    low, high = summary['models']['DSM']['slopes']
    assert low == pytest.approx(0.5, abs=0.05)
    assert high == pytest.approx(1.5, abs=0.1)


def test_as_count_is_set_by_its_vigilance(default_run):
    _, result, _ = default_run
    counts = result['counts']['AS']
    granularities = sorted(counts)
    assert [counts[g] for g in granularities] == sorted(counts.values(), reverse=True)
    for g in granularities:
        # one neuron per granularity step over the unit field, give or take the ends
        assert abs(counts[g] - 1.0 / g) <= 0.25 / g + 1


def test_as_recruits_all_its_neurons_in_the_first_sweep(default_run):
    _, _, summary = default_run
    m = summary['models']['AS']
    assert m['last_recruit_step'] <= m['first_sweep_steps']


def test_rl_gets_closer_to_targets_than_a_random_walk(default_run):
    _, result, _ = default_run
    assert np.mean(result['reach']['RL']) < 0.5 * np.mean(result['reach']['random walk'])


def test_same_seed_gives_identical_arrays():
    config = override(toy.ToyExperimentConfig(), {'seed': 4, 'reach.targets': 10})
    a, b = toy.run(config), toy.run(config)
    for key in a['trace']:
        np.testing.assert_array_equal(a['trace'][key], b['trace'][key])
    for name in a['reach']:
        np.testing.assert_array_equal(a['reach'][name], b['reach'][name])
    np.testing.assert_array_equal(a['laws'], b['laws'])


def test_the_literal_law_is_reachable_and_saturates():
    config = override(toy.ToyExperimentConfig(), {'toy.law': 'literal', 'reach.targets': 5})
    result = toy.run(config)
    assert result['trace']['x'].max() == 1.0
    assert np.sum(result['trace']['x'] >= 1.0) > 10


def test_reproduce_toy_writes_figures_data_and_summary(tmp_path, capsys):
    out = tmp_path / 'toy'
    rc = cli.main(['reproduce', 'toy', '--out', str(out), '--seed', '1', '--quiet',
                   '--set', 'reach.targets=5'])
    assert rc == 0
    for name in ('fig4a.png', 'fig4b.png', 'fig4c.png', 'fig5.png', 'fig4.csv', 'fig5.csv',
                 'summary.md', 'summary.json'):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / 'summary.json').read_text())
    assert isinstance(summary['models']['AS']['neurons'], int)
    dsm = summary['models']['DSM']
    assert isinstance(dsm['neurons'], int) and isinstance(dsm['first_recruit_x'], float)
    assert len(dsm['slopes']) == 2
    assert 'reach_error' in summary['models']['RL']
    assert (out / 'fig5.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'figures:' in capsys.readouterr().out


def test_reproduce_rejects_an_unknown_parameter_naming_it(tmp_path, capsys):
    rc = cli.main(['reproduce', 'toy', '--out', str(tmp_path), '--quiet',
                   '--set', 'dsm.vigilanse=0.1'])
    assert rc == 2
    assert "'dsm.vigilanse'" in capsys.readouterr().err
