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

"""The Katana experiment: its configuration, determinism, outputs and the paper's claims."""

import json
import os

from katana_sm.core.config import ConfigError
from katana_sm.experiments import katana
import numpy as np
import pytest

#: A protocol small enough for a test: the paper's shape, fewer steps and stops.
TINY = {'steps': 1200, 'tool.at_step': 800, 'eval.every': 400, 'eval.iterations': 400,
        'eval.stops': 10, 'eval.static_targets': 20, 'eval.static_steps': 60}


def test_every_number_of_the_protocol_is_a_parameter_with_the_papers_value():
    config = katana.make_config()
    assert config.eval.every == 1000 and config.tool.at_step == 21000
    assert config.eval.iterations == 5000 and config.eval.stops == 120
    assert config.tool.length == 0.15 and config.arm.step == 0.01
    assert config.eval.static_targets == 200 and config.eval.static_steps == 300
    assert config.eval.protocol == 'continuous' and config.eval.measure == 'stop_end'
    assert config.dsm.select == 'jointwise' and not config.dsm.respect_limits
    assert config.babble.mode == 'random'
    changed = katana.make_config({'as.vigilance': '0.9', 'eval.protocol': 'static'})
    assert changed.as_.vigilance == 0.9 and changed.eval.protocol == 'static'


@pytest.mark.parametrize('key, value', [
    ('eval.protocol', 'sometimes'), ('eval.nonsense', 1), ('tool.length', -1),
    ('babble.hold_max', 0), ('as.vigilance', 2), ('body', 'pybullet')])
def test_bad_parameters_are_errors_that_name_the_key(key, value):
    with pytest.raises(ConfigError) as err:
        katana.make_config({key: value})
    assert err.value.key == key


def test_same_seed_gives_identical_arrays():
    config = katana.make_config(TINY)
    a = katana.run_seed(config, 0)
    b = katana.run_seed(config, 0)
    assert [(e['step'], e['tool']) for e in a['evaluations']] == \
        [(0, False), (400, False), (800, False), (800, True), (1200, True)]
    for ea, eb in zip(a['evaluations'], b['evaluations']):
        assert ea['neurons'] == eb['neurons']
        for name in katana.MODELS:
            assert np.array_equal(ea['errors'][name], eb['errors'][name])
    c = katana.run_seed(config, 1)
    assert not np.array_equal(c['evaluations'][-1]['errors']['DSM'],
                              a['evaluations'][-1]['errors']['DSM'])


#: TINY's shape (evaluations before the tool, at it and after) at a quarter of its length:
#: what a pool must reproduce bit for bit does not depend on how long the runs are.
POOLED = {'steps': 300, 'tool.at_step': 200, 'eval.every': 100, 'eval.iterations': 100,
          'eval.stops': 4, 'eval.static_targets': 5, 'eval.static_steps': 20}


@pytest.mark.parametrize('protocol', ['continuous', 'static'])
def test_evaluations_in_a_pool_give_the_results_of_one_process_bit_for_bit(protocol):
    import concurrent.futures
    import multiprocessing
    config = katana.make_config({**POOLED, 'eval.protocol': protocol}, profile='best')
    alone = katana.run_seed(config, 0)
    seen, jobs, streams = [], [], []

    class Pool(concurrent.futures.ProcessPoolExecutor):
        def submit(self, fn, *args):
            if fn is katana._babble_stream:
                streams.append(args[2])
            else:
                jobs.append(args[3])
            return super().submit(fn, *args)

    with Pool(2, mp_context=multiprocessing.get_context('fork')) as pool:
        pooled = katana.run_seed(config, 0, seen.append, pool)
    # AS's random babbling (and COMBINED's goal babbling) ran in the pool beside DSM's
    # goal babbling, and every model of both groups (before and with the tool) was
    # evaluated there.
    assert sorted(streams) == sorted(key for key, names in katana._streams(config).items()
                                     if katana.MAIN_LEARNER not in names)
    assert 'shared' in streams
    assert sorted(jobs) == sorted(katana.MODELS * 2)
    assert pooled['goals'] == alone['goals'] and pooled['bounces'] == alone['bounces']
    assert [(e['step'], e['tool']) for e in pooled['evaluations']] == \
        [(e['step'], e['tool']) for e in alone['evaluations']]
    for a, b in zip(alone['evaluations'], pooled['evaluations']):
        assert a['neurons'] == b['neurons']
        for name in katana.MODELS:
            assert a['errors'][name].tobytes() == b['errors'][name].tobytes(), name
    # The progress of the jobs done elsewhere is counted too.
    assert sum(seen) == katana.work_units(config)


def test_combined_beside_as_and_dsm_learns_what_it_learns_in_a_stream_of_its_own():
    # The harness lets COMBINED read the AS and DSM of its stream (the paper's random
    # babbling feeds all the learners): its snapshots, and so its errors, must be those
    # of a COMBINED that learns alone, across the tool's reset too.
    config = katana.make_config({'steps': 600, 'eval.every': 300, 'tool.at_step': 450})
    names = katana._streams(config)['shared']
    assert {'AS', 'DSM', 'COMBINED'} <= set(names)
    beside = katana._babble_stream(config, 0, 'shared', names)['snapshots']
    alone = katana._babble_stream(config, 0, 'shared', ('COMBINED',))['snapshots']
    pairs = [(b['COMBINED'], a['COMBINED']) for tool in (False, True)
             for b, a in zip(beside[tool], alone[tool])]
    assert len(pairs) == 5 and pairs[-1][1].n_neurons > 20
    for b, a in pairs:
        b, a = b.state_dict(), a.state_dict()
        assert sorted(b) == sorted(a) and all(np.array_equal(b[k], a[k]) for k in a)


def test_static_protocol_measures_every_target():
    config = katana.make_config({**TINY, 'eval.protocol': 'static'})
    result = katana.run_seed(config, 0)
    for ev in result['evaluations']:
        for name in katana.MODELS:
            assert ev['errors'][name].shape == (20,)


def test_several_sequences_keep_the_papers_first_and_add_sequences_of_their_own():
    one = katana.run_seed(katana.make_config(TINY), 0)
    three = katana.run_seed(katana.make_config({**TINY, 'eval.sequences': 3}), 0)
    stops = TINY['eval.stops']
    for a, b in zip(one['evaluations'], three['evaluations']):
        assert (a['step'], a['tool']) == (b['step'], b['tool'])
        for name in katana.MODELS:
            assert b['errors'][name].shape == (3 * stops,)
            # The first sequence is the paper's, and its errors are the one-sequence run's.
            assert b['errors'][name][:stops].tobytes() == a['errors'][name].tobytes()
    oracle = three['evaluations'][0]['errors']['oracle'].reshape(3, stops)
    assert not np.array_equal(oracle[0], oracle[1])
    assert not np.array_equal(oracle[1], oracle[2])


def test_each_extra_sequence_is_recorded_from_its_own_exploration():
    from katana_sm.core.protocol import build_tasks, sequence_generator
    config = katana.make_config({**TINY, 'eval.sequences': 3})
    arm = config.arm.body(config.tool.length)
    tool_arm = arm.with_tool(config.tool.length)

    def tasks(seed):
        rng_task, rng_static = (np.random.default_rng(s)
                                for s in katana._seed_sequences(seed)[1:])
        return build_tasks(config, arm, tool_arm, rng_task, rng_static, seed)
    a, b = tasks(0), tasks(1)
    assert len(a['sequences']) == len(a['sequences_tool']) == 3
    assert a['sequences'][0] is a['continuous'] and a['sequences_tool'][0] is \
        a['continuous_tool']
    targets = [t.targets for t in a['sequences']]
    assert not np.array_equal(targets[0], targets[1])
    assert not np.array_equal(targets[1], targets[2])
    # Seed 1's second sequence is not seed 0's.
    assert not np.array_equal(b['sequences'][1].targets, targets[1])
    # Every stop of every sequence is reachable with the tool, as the paper's are.
    for task in a['sequences_tool']:
        np.testing.assert_allclose(tool_arm.forward(task.stop_postures), task.stop_targets,
                                   atol=1e-9)
    with pytest.raises(ValueError, match='numbered from 1'):
        sequence_generator(0, 0)
    rng_task, rng_static = (np.random.default_rng(s) for s in katana._seed_sequences(0)[1:])
    with pytest.raises(ValueError, match='run seed'):
        build_tasks(config, arm, tool_arm, rng_task, rng_static)


def test_the_stop_figure_shows_each_seeds_and_sequences_stops_of_the_last_evaluations(
        tmp_path):
    from katana_sm.experiments import katana_stops
    config = katana.make_config({**TINY, 'eval.sequences': 2})
    results = katana.run_seeds(config, 2)
    step, errors = katana_stops.per_stop_errors(results, config, tool=False)
    assert step == TINY['tool.at_step']
    assert errors['DSM'].shape == (2 * 2, TINY['eval.stops'])
    last = [e for e in results[1]['evaluations'] if not e['tool']][-1]
    np.testing.assert_array_equal(errors['AS'][2:], last['errors']['AS'].reshape(2, -1))
    step, _ = katana_stops.per_stop_errors(results, config, tool=True)
    assert step == TINY['steps']
    path = katana_stops.write_stop_figure(results, config, str(tmp_path))
    assert os.path.getsize(path) > 10000
    static = katana.make_config({**TINY, 'eval.protocol': 'static'})
    assert katana_stops.write_stop_figure(results, static, str(tmp_path)) is None


@pytest.mark.parametrize('key, value', [('eval.sequences', 0), ('eval.lost_m', 0.0)])
def test_bad_sequence_counts_and_lost_thresholds_name_their_key(key, value):
    with pytest.raises(ConfigError) as err:
        katana.make_config({key: value})
    assert err.value.key == key


def test_reproduce_writes_figures_curves_and_summaries(tmp_path):
    out = tmp_path / 'katana'
    summary = katana.reproduce(str(out), seeds=2, overrides=TINY, progress=False)
    for name in ('fig7a.png', 'fig7b.png', 'fig8a.png', 'fig8b.png', 'stops.png', 'summary.md',
                 'summary.json', 'curves_seed0.csv', 'curves_seed1.csv'):
        assert os.path.getsize(out / name) > 0, name
    with open(out / 'summary.json', encoding='utf-8') as stream:
        stored = json.load(stream)
    assert stored['seeds'] == [0, 1] and stored['wall_time_s'] > 0
    for model in ('AS', 'DSM', 'RL', 'NN', 'oracle'):
        row = stored['models'][model]
        for key in ('error_before_tool_m', 'error_after_tool_m', 'error_final_m',
                    'recovery_steps', 'neurons_before_tool', 'neurons_final',
                    'median_before_tool_m', 'p90_before_tool_m', 'lost_before_tool',
                    'lost_after_tool', 'lost_final'):
            assert set(row[key]) >= {'mean', 'spread'}, (model, key)
    # Lost stops are counted per sequence of stops, as the per-stop errors say.
    per_seed = [np.sum(r['evaluations'][-1]['errors']['DSM'] > 0.05)
                for r in katana.run_seeds(katana.make_config(TINY), 2)]
    assert stored['models']['DSM']['lost_final']['mean'] == pytest.approx(np.mean(per_seed),
                                                                          abs=1e-12)
    assert stored['models']['RL']['neurons_final']['mean'] == 0
    # The reference remembers every babbling sample.
    assert stored['models']['NN']['neurons_final']['mean'] == TINY['steps']
    assert summary['models']['DSM']['neurons_final']['mean'] > 0
    with open(out / 'curves_seed0.csv', encoding='utf-8') as stream:
        lines = stream.read().splitlines()
    assert lines[0].startswith('seed,step,tool,model,neurons,mean_m')
    assert lines[0].endswith(',lost')
    assert len(lines) == 1 + 5 * len(katana.MODELS)  # 5 evaluations of every model


#: The paper's own babbling length before the tool (3 seeds): shorter protocols do not
#: show claim 2, DSM only passes RL and AS after ~10,000 steps. Evaluated only where the
#: claims below are read, just before and just after the tool (the run ends there); the
#: evaluations shortened (2000 iterations and 48 stops instead of 5000 and 120): the
#: orderings below hold with the paper's evaluations too.
CLAIMS = {'steps': 21000, 'tool.at_step': 21000, 'eval.every': 21000,
          'eval.iterations': 2000, 'eval.stops': 48, 'eval.from_step': 21000}


@pytest.fixture(scope='module')
def claim_runs():
    config = katana.make_config(CLAIMS)
    results = katana.run_seeds(config, 3)
    return [katana.seed_summary(r, config) for r in results]


def _mean(rows, model, key):
    return float(np.mean([row[model][key] for row in rows]))


def test_dsm_reaches_nearer_than_rl_before_the_tool(claim_runs):
    assert _mean(claim_runs, 'DSM', 'error_before_tool_m') < \
        _mean(claim_runs, 'RL', 'error_before_tool_m')


def test_as_reaches_nearer_than_rl_before_the_tool(claim_runs):
    assert _mean(claim_runs, 'AS', 'error_before_tool_m') < \
        _mean(claim_runs, 'RL', 'error_before_tool_m')


def test_the_tool_makes_both_learned_models_reach_worse_at_first(claim_runs):
    # Whether AS jumps more than DSM (the paper's claim 3) is measured in docs/results.md,
    # not asserted here; what is asserted is that the tool, unknown to both models,
    # first makes both of them worse.
    for model in ('AS', 'DSM'):
        assert _mean(claim_runs, model, 'error_after_tool_m') > \
            _mean(claim_runs, model, 'error_before_tool_m'), model


def test_from_step_skips_the_evaluations_before_it_but_the_tools_and_the_last():
    config = katana.make_config(dict(TINY, **{'eval.from_step': 700, 'eval.every': 200}))
    steps = [(e['step'], e['tool']) for e in katana.run_seed(config, 0)['evaluations']]
    assert steps == [(800, False), (800, True), (1000, True), (1200, True)]
