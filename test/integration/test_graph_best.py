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

"""The best profile as a node graph: DSM and COMBINED explore on their own, as in the harness."""

from katana_sm.experiments.katana import make_config, run_seed
from katana_sm.graphs import config_file
from katana_sm.profiles import profile_path
import numpy as np
import pytest
from test_graph_learning import (by_model, LOCKSTEP, LOCKSTEP_EVALUATIONS, LOCKSTEP_YAML,
                                 run_paper_graph)

pytestmark = pytest.mark.timeout(300)

#: Shorter goals, so that the lock-step graph's 300-step run holds several and their
#: trips home. (In lock-step, the graph's numbers are the harness's at any length.)
GOAL_EVERY = 30
GOALS_YAML = f"""
/babbling:
  ros__parameters:
    babble:
      goal_every: {GOAL_EVERY}
/dsm/dsm_controller:
  ros__parameters:
    babble:
      goal_every: {GOAL_EVERY}
/combined/combined_controller:
  ros__parameters:
    babble:
      goal_every: {GOAL_EVERY}
"""


@pytest.fixture(scope='module')
def best_run(tmp_path_factory, loopback_node_domain):
    with open(profile_path('best'), encoding='utf-8') as stream:
        best = stream.read()
    return run_paper_graph(tmp_path_factory.mktemp('best'),
                           {'lockstep.yaml': LOCKSTEP_YAML, 'best.yaml': best,
                            'goals.yaml': GOALS_YAML}, timeout_s=250.0)


def test_the_best_profile_is_a_params_file_the_graph_and_the_harness_read_alike():
    assert profile_path('best') == config_file('best')
    config = make_config(profile='best')
    assert config.babble.mode == 'goal' and config.dsm.interpolation == 'local_linear'


def test_under_the_best_profile_the_graph_reaches_as_the_harness_does(best_run):
    assert best_run['code'] == 0, best_run['logs']['reaching_task']
    assert all(code == 0 for code in best_run['codes'].values()), best_run['codes']
    config = make_config(dict(LOCKSTEP, **{'eval.static_targets': 2, 'eval.static_steps': 2,
                                           'babble.goal_every': GOAL_EVERY}), profile='best')
    result = run_seed(config)
    # DSM and COMBINED sought goals of their own (and went home between them) on their
    # arms, COMBINED through its rule, between trials that must leave its babbling be...
    for model in ('DSM', 'COMBINED'):
        goals, reached = result['goals'][model]
        assert goals >= 5, model
    harness = {(ev['step'], model): ev for ev in result['evaluations']
               for model in ('AS', 'DSM', 'COMBINED')}
    for model in ('AS', 'DSM', 'COMBINED'):
        rows = by_model(best_run['rows'], model)
        assert sorted(rows) == list(LOCKSTEP_EVALUATIONS)
        for step, row in rows.items():
            ev = harness[(step, model)]
            # ...and the graph's arm went exactly where the harness's did.
            assert int(row['neurons']) == ev['neurons'][model], (model, step)
            assert float(row['mean_m']) == pytest.approx(float(np.mean(ev['errors'][model])),
                                                         abs=1e-9), (model, step)
