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

"""Profiles: one params file sets a model the same way in the graph and in the harness."""

import os

from katana_sm import cli
from katana_sm.core.config import ConfigError
from katana_sm.experiments import ablation, compare, katana
from katana_sm.ros.params import load_params_file
import numpy as np
import pytest

PROFILE = """\
/dsm/dsm_controller:
  ros__parameters:
    mode: lockstep
    dsm:
      vigilance: 0.02
      select: exhaustive
/as/as_controller:
  ros__parameters:
    as:
      vigilance: 0.97
/babbling:
  ros__parameters:
    seed: 3
    babble:
      hold_max: 40
"""


def write(tmp_path, text, name='mine.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_the_harness_takes_the_groups_the_nodes_declare_and_nothing_else(tmp_path):
    config = katana.make_config(profile=write(tmp_path, PROFILE))
    assert config.dsm.vigilance == 0.02 and config.dsm.select == 'exhaustive'
    assert config.as_.vigilance == 0.97 and config.babble.hold_max == 40
    # Node-only keys (mode, the babbling's seed) are not the harness's.
    assert config.seed == 0
    # The graph reads the very same values from the same file.
    assert load_params_file(write(tmp_path, PROFILE), '/dsm/dsm_controller')['dsm.vigilance'] \
        == 0.02


def test_set_overrides_win_over_the_profile(tmp_path):
    config = katana.make_config({'dsm.vigilance': '0.05'}, profile=write(tmp_path, PROFILE))
    assert config.dsm.vigilance == 0.05 and config.dsm.select == 'exhaustive'


def test_no_profile_and_the_paper_profile_are_the_defaults():
    assert katana.make_config(profile='paper') == katana.make_config() == \
        katana.KatanaExperimentConfig()


def test_two_sections_that_disagree_are_an_error_naming_both(tmp_path):
    text = PROFILE + '/other/dsm_controller:\n  ros__parameters:\n    dsm:\n      vigilance: 0.5\n'
    with pytest.raises(ConfigError) as err:
        katana.make_config(profile=write(tmp_path, text))
    assert err.value.key == 'dsm.vigilance'
    assert '/dsm/dsm_controller' in str(err.value) and '/other/dsm_controller' in str(err.value)


def test_a_bad_value_in_a_profile_names_the_key(tmp_path):
    text = '/dsm/dsm_controller:\n  ros__parameters:\n    dsm:\n      vigilence: 0.1\n'
    with pytest.raises(ConfigError) as err:
        katana.make_config(profile=write(tmp_path, text))
    assert err.value.key == 'dsm.vigilence'


def test_an_unknown_profile_is_an_error_listing_the_known_ones(capsys, tmp_path):
    with pytest.raises(ConfigError) as err:
        katana.make_config(profile='nonesuch')
    assert 'nonesuch' in str(err.value) and 'paper' in str(err.value)
    code = cli.main(['reproduce', 'katana', '--out', str(tmp_path), '--profile', 'nonesuch'])
    assert code == 2 and "no profile 'nonesuch'" in capsys.readouterr().err


def test_a_malformed_profile_names_the_file_and_section(tmp_path):
    path = write(tmp_path, '/dsm/dsm_controller:\n  dsm:\n    vigilance: 0.1\n')
    with pytest.raises(ConfigError) as err:
        katana.make_config(profile=path)
    assert path in str(err.value) and '/dsm/dsm_controller' in str(err.value)


#: A protocol small enough for a test (the ablation's shape, far fewer steps).
TINY_BOTH = {'steps': 300, 'eval.every': 300, 'eval.static_targets': 6,
             'eval.static_steps': 40, 'babble.goal_every': 60, 'eval.iterations': 80,
             'eval.stops': 4, 'tool.at_step': 10 ** 9}


def test_the_best_profile_sets_every_mean_of_the_ablation_and_nothing_else():
    labels = [label for label, _ in ablation.variants('best')]
    assert labels[0] == 'paper' and labels[-1] == 'best'
    extensions = [name for name, values in ablation.EXTENSIONS.items()
                  if not set(values) & {k for keys in ablation.MEANS.values() for k in keys}]
    assert len(labels) == 2 + 2 * len(ablation.MEANS) + 2 * len(extensions)
    best = dict(ablation.variants('best'))['best']
    assert katana.make_config(best) == katana.make_config(profile='best')
    # Less a mean, its parameters are back at the paper's values.
    less = dict(ablation.variants('best'))['best - local-linear laws']
    assert katana.make_config(less).dsm.interpolation == 'winner'
    assert katana.make_config(less).dsm.select == 'exhaustive'


def test_every_extension_the_profile_leaves_off_is_measured_alone_on_both_profiles():
    by = dict(ablation.variants('best'))
    best = by['best']
    for name, values in ablation.EXTENSIONS.items():
        if set(values) & set(best):
            continue
        assert by[f'paper + {name}'] == values
        assert by[f'best + {name}'] == dict(best, **values)
        # Each is off in the paper's and the best profile, on in its two variants.
        config = katana.make_config(by[f'best + {name}'])
        for key, value in values.items():
            group, field = key.split('.')
            group = 'as_' if group == 'as' else group
            assert getattr(getattr(config, group), field) == value
            assert getattr(getattr(katana.make_config(), group), field) != value


def test_the_best_profile_differs_from_the_paper_only_where_the_paper_is_silent():
    paper, best = katana.make_config(), katana.make_config(profile='best')
    assert paper.dsm.select == 'jointwise' and best.dsm.select == 'exhaustive'
    assert best.babble.mode == 'goal' and best.babble.goal_models == ('DSM', 'COMBINED')
    assert paper.dsm.recover_beyond == 0.0 and best.dsm.recover_beyond == 0.5
    assert paper.babble.sweep_share == 0.0 and best.babble.sweep_share == 0.0
    # The protocol, the body and the thresholds are the paper's in both.
    for group in ('eval', 'tool', 'arm'):
        assert getattr(paper, group) == getattr(best, group)
    assert best.dsm.vigilance == paper.dsm.vigilance and best.as_.vigilance == paper.as_.vigilance


def test_the_ablation_runs_every_variant_on_both_tasks_and_writes_its_tables(tmp_path):
    rows = ablation.run(str(tmp_path), seeds=1, protocol=TINY_BOTH, workers=1,
                        progress=False)
    assert [r['variant'] for r in rows] == [label for label, _ in ablation.variants()]
    table = (tmp_path / 'summary.md').read_text()
    assert table.count('| best - goal babbling from home |') == 2
    assert '## Continuous task' in table and '## Static task' in table
    lines = (tmp_path / 'ablation.csv').read_text().splitlines()
    assert len(lines) == 1 + len(rows) * 2 * len(ablation.TABLE_MODELS)
    by = {r['variant']: r for r in rows}
    for task in ablation.TASKS:
        # Under best, AS keeps the random babbling: less the adaptive step, it is the
        # paper's AS.
        assert by['paper'][task]['AS']['per_seed_mean_m'] == \
            by['best - adaptive step'][task]['AS']['per_seed_mean_m']
    # The continuous cells are the harness's own numbers for the same protocol (which
    # evaluates its snapshots in one batch: the fits' sums may round otherwise).
    config = katana.make_config({**TINY_BOTH, 'workers': 1}, profile='best')
    result = katana.run_seeds(config, 1)[0]
    errors = result['evaluations'][-1]['errors']['DSM']
    assert by['best']['continuous']['DSM']['per_seed_mean_m'] == pytest.approx(
        [float(errors.mean())], rel=0, abs=1e-12)
    assert by['best']['continuous']['DSM']['per_seed_lost'] == [float(np.sum(errors > 0.05))]


def test_the_ablation_measures_one_task_when_asked_and_refuses_another(tmp_path):
    # Which task is measured, not what: every variant on a yet smaller protocol.
    smaller = dict(TINY_BOTH, **{'steps': 60, 'eval.every': 60, 'babble.goal_every': 30,
                                 'eval.static_targets': 2, 'eval.static_steps': 20})
    rows = ablation.run(str(tmp_path), seeds=1, protocol=smaller, workers=1,
                        progress=False, task='static')
    assert 'continuous' not in rows[0] and 'static' in rows[0]
    with pytest.raises(ConfigError) as err:
        ablation.run(str(tmp_path), seeds=1, protocol=TINY_BOTH, workers=1, progress=False,
                     task='sideways')
    assert err.value.key == 'task'


def test_compare_draws_two_profiles_and_refuses_a_directory_that_is_no_run(tmp_path):
    protocol = {'steps': 400, 'tool.at_step': 200, 'eval.every': 200, 'eval.iterations': 60,
                'eval.stops': 3, 'babble.goal_every': 50}
    for profile in ('paper', 'best'):
        katana.reproduce(str(tmp_path / profile), overrides=protocol, progress=False,
                         profile=profile)
    files = compare.compare([str(tmp_path / 'paper'), str(tmp_path / 'best')],
                            str(tmp_path / 'both'))
    names = {os.path.basename(f) for f in files}
    assert names == {'compare_error.png', 'compare_neurons.png', 'compare.md'}
    table = (tmp_path / 'both' / 'compare.md').read_text()
    assert '| paper |' in table and '| best |' in table
    with pytest.raises(compare.CompareError, match='not an output'):
        compare.compare([str(tmp_path)], str(tmp_path / 'x'))
