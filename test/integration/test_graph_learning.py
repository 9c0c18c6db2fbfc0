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

"""The paper's graph, shortened, as real processes: babbling then reaching lowers the error."""

import csv
import threading
import time

from katana_sm.core.strategies import names
from katana_sm.experiments.katana import make_config, run_seed
from katana_sm.graphs import graph
from nodes_support import NodeProcess
import numpy as np
import pytest
import yaml

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(240)

#: 600 babbling steps, an evaluation every 300 (three in all) of 240 iterations and
#: 8 stops; the tool comes after the end, so never.
SHORT = {'steps': 600, 'eval.every': 300, 'eval.iterations': 240, 'eval.stops': 8,
         'tool.at_step': 100000}


def task_yaml(protocol):
    """Return a params file giving the reaching task ``protocol`` (dotted keys nested)."""
    values = {}
    for key, value in protocol.items():
        *groups, name = key.split('.')
        node = values
        for group in groups:
            node = node.setdefault(group, {})
        node[name] = value
    return yaml.safe_dump({'/reaching_task': {'ros__parameters': values}})


SHORT_YAML = task_yaml(SHORT)
EVALUATIONS = (0, 300, 600)
#: The lock-step graphs' protocol, half of :data:`SHORT` (which the real-time graph
#: keeps, its bounds measured with it): 300 babbling steps, an
#: evaluation every 150 of 120 iterations and 8 stops. Lock-step numbers are the
#: harness's exactly at any length; the harness halves AS's and DSM's step-0 error by
#: step 150 and 300 here too (seed 0, mm: 308 at step 0; AS 52 and 75, DSM 27 and 27).
LOCKSTEP = {'steps': 300, 'eval.every': 150, 'eval.iterations': 120, 'eval.stops': 8,
            'tool.at_step': 100000}
LOCKSTEP_YAML = task_yaml(LOCKSTEP)
LOCKSTEP_EVALUATIONS = (0, 150, 300)


def run_paper_graph(tmp, params, timeout_s, env_of=None, meddle=None, arms=None,
                    arguments=None):
    """
    Run the paper's graph with ``params`` files (``{name: YAML}``) to the task's end.

    :param arguments: the graph's launch arguments (``{'mode': 'realtime'}``), as
        ``katana-sm launch paper`` takes them.

    :param env_of: ``env_of(spec)`` gives a node's extra environment (default: none).
    :param meddle: ``meddle(nodes, done)`` runs in a thread while the task runs, until
        the :class:`threading.Event` ``done`` is set (before any node is stopped).
    :param arms: the namespaces of the arms to run (default: every strategy's).
    :return: the conductor's exit code, every node's, the CSV rows, the logs, the wall time.
    """
    if arms is not None:
        params = dict(params, **{'arms.yaml': yaml.safe_dump(
            {f'/{node}': {'ros__parameters': {'arms': list(arms)}}
             for node in ('babbling', 'reaching_task', 'metrics_recorder')})})
    files = []
    for name, text in params.items():
        (tmp / name).write_text(text)
        files.append(tmp / name)
    csv_path = tmp / 'metrics.csv'
    nodes = [NodeProcess(spec, tmp / f'{spec.label.replace("/", "_")}.log',
                         **(env_of(spec) if env_of else {}))
             for spec in graph('paper', files, csv_path=str(csv_path), arguments=arguments)
             if arms is None or spec.namespace is None or spec.namespace in arms]
    conductor = next(n for n in nodes if n.spec.module.endswith('reaching_task'))
    started = time.monotonic()
    done = threading.Event()
    meddler = threading.Thread(target=meddle, args=(nodes, done)) if meddle else None
    try:
        if meddler:
            meddler.start()
        code = conductor.wait(timeout_s=timeout_s)
    finally:
        done.set()
        if meddler:
            meddler.join()
        codes = {n.spec.label: n.stop(grace_s=5.0) for n in nodes}
    logs = {n.spec.label: n.log() for n in nodes}
    with open(csv_path, newline='') as stream:
        rows = list(csv.DictReader(stream))
    return {'code': code, 'codes': codes, 'rows': rows, 'logs': logs,
            'wall_s': time.monotonic() - started}


def run_short_graph(tmp, env_of=None, timeout_s=200.0):
    """Run the shortened lock-step graph to its end (see :func:`run_paper_graph`)."""
    return run_paper_graph(tmp, {'short.yaml': LOCKSTEP_YAML}, timeout_s, env_of)


@pytest.fixture(scope='module')
def graph_run(tmp_path_factory, loopback_node_domain):
    """Run the shortened lock-step graph to its end; return the CSV rows and the logs."""
    return run_short_graph(tmp_path_factory.mktemp('graph'))


def by_model(rows, model):
    return {int(r['step']): r for r in rows if r['model'] == model}


def test_the_conductor_runs_the_protocol_to_its_end_and_every_node_stops_cleanly(graph_run):
    assert graph_run['code'] == 0, graph_run['logs']['reaching_task']
    assert 'protocol done' in graph_run['logs']['reaching_task']
    # SIGINT is enough for every node: none needed SIGKILL (exit code -9).
    assert all(code == 0 for code in graph_run['codes'].values()), graph_run['codes']


def test_the_csv_has_one_row_per_model_and_evaluation_with_every_stop_measured(graph_run):
    rows = graph_run['rows']
    assert sorted((int(r['step']), r['model']) for r in rows) == sorted(
        (step, model) for step in LOCKSTEP_EVALUATIONS for model in names())
    for row in rows:
        assert (row['stops'], row['missing'], row['tool']) == ('8', '0', 'False'), row
        assert np.isfinite(float(row['mean_m']))


def test_babbling_then_reaching_lowers_the_error_of_as_and_dsm(graph_run):
    for model in ('AS', 'DSM'):
        rows = by_model(graph_run['rows'], model)
        # At step 0 nothing is learned: the arm does not move, no neuron.
        assert rows[0]['neurons'] == '0'
        first = float(rows[0]['mean_m'])
        for step in LOCKSTEP_EVALUATIONS[1:]:
            assert int(rows[step]['neurons']) > 0, (model, rows[step])
            assert float(rows[step]['mean_m']) < 0.5 * first, (model, step, rows)


def test_the_graph_reaches_as_the_lock_step_harness_does_on_the_same_seed(graph_run):
    # Every strategy, RL too: each evaluation draws from its trial generator in both.
    config = make_config(dict(LOCKSTEP, **{'eval.static_targets': 2,
                                           'eval.static_steps': 2}))
    harness = {(ev['step'], model): ev for ev in run_seed(config)['evaluations']
               for model in names()}
    for model in names():
        for step, row in by_model(graph_run['rows'], model).items():
            ev = harness[(step, model)]
            errors = ev['errors'][model]
            assert float(row['mean_m']) == pytest.approx(float(np.mean(errors)), abs=1e-12), \
                (model, step)
            assert int(row['neurons']) == ev['neurons'][model], (model, step)
