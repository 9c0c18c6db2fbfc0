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

"""
The ablation of the ``best`` profile: what each of its means does alone, and without it.

``katana-sm ablate --seeds N --out DIR`` babbles for the paper's learning budget
(21,000 arm steps, no tool) under: the paper's profile; the paper's plus each mean
alone; the best profile less each mean; the best profile; and, for each extension
the profile leaves off (:data:`EXTENSIONS`), the paper's and the best profile plus
it, so that every extension is measured alone. Each variant's final
snapshots then reach on the continuous task (the paper's: 120 stops of a target
sequence) and on the static one (``--task`` picks one or both), from the same
babbling. A *mean* is a named group of the best profile's parameters (:data:`MEANS`;
a test checks that they are exactly the profile's). It writes ``ablation.csv``,
``ablation.json`` and a table per task in ``summary.md``.
"""

import concurrent.futures
import csv
import dataclasses
import json
import multiprocessing
import os
import time

from katana_sm.core.config import as_dict, ConfigError
from katana_sm.core.metrics import mean_spread
from katana_sm.experiments import katana
from katana_sm.experiments.katana_results import stats_of
from katana_sm.profiles import harness_overrides

#: The best profile's means, each a group of its parameters (dotted names).
#: A mean of DSM's or AS's is COMBINED's parts' too (``combined.dsm.select``), so that
#: its parts stay the standalone models.
MEANS = {
    'exhaustive selection': ('dsm.select', 'combined.dsm.select'),
    'adaptive step': ('dsm.magnitude', 'as.magnitude', 'combined.dsm.magnitude',
                      'combined.as.magnitude'),
    'joint limits known': ('dsm.respect_limits', 'combined.dsm.respect_limits'),
    'local-linear laws': ('dsm.interpolation', 'combined.dsm.interpolation'),
    'learning the fitted laws': ('dsm.learn_interpolated', 'combined.dsm.learn_interpolated'),
    'recovery': ('dsm.recover_beyond', 'dsm.recover_within', 'combined.dsm.recover_beyond',
                 'combined.dsm.recover_within'),
    'goal babbling from home': ('babble.mode', 'babble.goal_models', 'babble.goal_home',
                                'babble.goal_every', 'babble.goal_noise',
                                'babble.goal_tolerance_m'),
}

#: Extensions the profile does not set, each measured alone beside its means: on the
#: paper's profile and on the profile (``+``), at the values given here. An extension
#: the profile sets is one of its :data:`MEANS` instead.
EXTENSIONS = {
    'posture criterion': {'dsm.posture_weight': 0.05},
    'recovery': {'dsm.recover_beyond': 0.5, 'dsm.recover_within': 0.4},
    # Sweeps act within goal babbling only: on the paper's profile (random babbling)
    # the variant is the paper's, by construction.
    'joint-space sweeps': {'babble.sweep_share': 0.5, 'babble.sweep_noise': 0.7},
}

#: The protocol of every run: the tasks once the budget is spent, no tool.
PROTOCOL = {'steps': 21000, 'tool.at_step': 10 ** 9, 'eval.every': 21000}

#: The tasks an ablation can measure.
TASKS = ('continuous', 'static')

#: Models in the table: the strategies that learn, then the references (RL learns
#: nothing, so no mean of the profile changes it).
TABLE_MODELS = katana.LEARNERS + tuple(r.name for r in katana.REFERENCES)

#: Statistics of each model and task, each a mean and s.d. over seeds.
STATS = ('mean', 'median', 'p90', 'within', 'lost')


def _default(name):
    value = as_dict(katana.KatanaExperimentConfig())
    for part in name.split('.'):
        value = value[part]
    return value


def variants(profile='best'):
    """
    Return ``[(label, overrides)]``.

    In order: the paper's profile; the paper's plus each mean alone, then plus each
    extension of :data:`EXTENSIONS` that the profile does not set; the profile less
    each mean; the profile plus each of those extensions; the profile.

    :raises ConfigError: when :data:`MEANS` and the profile's parameters differ.
    """
    best = harness_overrides(profile, katana.harness_groups())
    named = {k for keys in MEANS.values() for k in keys}
    if named != set(best):
        raise ConfigError('profile', f'the ablation means name {sorted(named)}, the profile '
                          f'{profile!r} sets {sorted(best)}')
    extensions = {name: values for name, values in EXTENSIONS.items()
                  if not set(values) & named}
    out = [('paper', {})]
    for mean, keys in MEANS.items():
        out.append((f'paper + {mean}', {k: best[k] for k in keys}))
    for name, values in extensions.items():
        out.append((f'paper + {name}', dict(values)))
    for mean, keys in MEANS.items():
        less = dict(best)
        less.update({k: _default(k) for k in keys})
        out.append((f'{profile} - {mean}', less))
    for name, values in extensions.items():
        out.append((f'{profile} + {name}', dict(best, **values)))
    out.append((profile, dict(best)))
    return out


def final_errors(config, seed_index=0, tasks=TASKS):
    """
    Babble one seed of ``config`` and reach on ``tasks`` with its final snapshots.

    The babbling is the harness's own (:func:`katana.run_seed`'s streams); only the
    snapshots at ``config.steps`` reach, once per task.

    :return: ``{'seed', 'neurons': {model: n}, 'errors': {task: {model: errors (m)}}}``.
    """
    seed = config.seed + seed_index
    arm, _, built = katana.seed_tasks(config, seed)
    parts = [katana._babble_stream(config, seed, key, names)['snapshots'][False]
             for key, names in katana._streams(config).items()]
    final = katana._join(parts)[-1:]
    errors = {}
    for task in tasks:
        cfg = dataclasses.replace(config, eval=dataclasses.replace(config.eval, protocol=task))
        jobs = katana._group_jobs(cfg, arm, built, final, seed)
        errors[task] = {name: katana._evaluate_model(*jobs[name])[0]
                        for name in TABLE_MODELS}
    neurons = {name: final[0][name].n_neurons if name in final[0] else 0
               for name in TABLE_MODELS}
    return {'seed': seed, 'neurons': neurons, 'errors': errors}


def _row(label, config, results, tasks):
    row = {'variant': label, 'seeds': [r['seed'] for r in results]}
    for task in tasks:
        cfg = dataclasses.replace(config, eval=dataclasses.replace(config.eval, protocol=task))
        row[task] = {}
        for name in TABLE_MODELS:
            stats = [stats_of(r['errors'][task][name], cfg) for r in results]
            cell = {key: mean_spread([s[key] for s in stats]) for key in STATS}
            cell['neurons'] = mean_spread([r['neurons'][name] for r in results])
            cell['per_seed_mean_m'] = [s['mean'] for s in stats]
            cell['per_seed_lost'] = [s['lost'] for s in stats]
            row[task][name] = cell
    return row


def run(out_dir, seeds=10, profile='best', protocol=None, workers=2, progress=True,
        task='both'):
    """
    Run the ablation and write its outputs; return the rows.

    :param protocol: overrides of :data:`PROTOCOL` (tests run a shorter one).
    :param task: ``continuous``, ``static`` or ``both``.
    :return: one row per variant: ``variant``, ``seeds`` and, per task, per model of
        :data:`TABLE_MODELS`, each of :data:`STATS` and ``neurons`` as ``{'mean',
        'spread', 'count'}`` over seeds, with ``per_seed_mean_m`` and ``per_seed_lost``.
    """
    from tqdm import tqdm

    tasks = TASKS if task == 'both' else (task,)
    if not set(tasks) <= set(TASKS):
        raise ConfigError('task', f'must be one of continuous, static, both; got {task!r}')
    os.makedirs(out_dir, exist_ok=True)
    protocol = dict(PROTOCOL, **(protocol or {}))
    started = time.perf_counter()
    todo = variants(profile)
    configs = [katana.make_config(dict(overrides, **protocol)) for _, overrides in todo]
    jobs = [(v, k) for v in range(len(todo)) for k in range(int(seeds))]
    done = {}
    with tqdm(total=len(jobs), desc='ablation', disable=not progress, leave=False) as bar:
        if workers > 1:
            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context('fork' if 'fork' in methods else 'spawn')
            with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
                futures = {pool.submit(final_errors, configs[v], k, tasks): (v, k)
                           for v, k in jobs}
                for future in concurrent.futures.as_completed(futures):
                    done[futures[future]] = future.result()
                    bar.update()
        else:
            for v, k in jobs:
                done[v, k] = final_errors(configs[v], k, tasks)
                bar.update()
    rows = [_row(label, configs[v], [done[v, k] for k in range(int(seeds))], tasks)
            for v, (label, _) in enumerate(todo)]
    wall = time.perf_counter() - started
    with open(os.path.join(out_dir, 'ablation.json'), 'w', encoding='utf-8') as stream:
        json.dump({'profile': profile, 'protocol': protocol, 'tasks': list(tasks),
                   'rows': rows, 'wall_time_s': wall}, stream, indent=2)
    with open(os.path.join(out_dir, 'ablation.csv'), 'w', newline='', encoding='utf-8') as f:
        writer = csv.writer(f)
        writer.writerow(['variant', 'task', 'model', 'mean_m', 'mean_spread_m', 'median_m',
                         'p90_m', 'within', 'lost', 'lost_spread', 'neurons', 'seeds'])
        for row in rows:
            for t in tasks:
                for name in TABLE_MODELS:
                    cell = row[t][name]
                    writer.writerow([row['variant'], t, name, f"{cell['mean']['mean']:.6g}",
                                     f"{cell['mean']['spread']:.6g}",
                                     f"{cell['median']['mean']:.6g}",
                                     f"{cell['p90']['mean']:.6g}",
                                     f"{cell['within']['mean']:.4g}",
                                     f"{cell['lost']['mean']:.4g}",
                                     f"{cell['lost']['spread']:.4g}",
                                     f"{cell['neurons']['mean']:.6g}", len(row['seeds'])])
    with open(os.path.join(out_dir, 'summary.md'), 'w', encoding='utf-8') as stream:
        stream.write(markdown(rows, protocol, wall, tasks))
    return rows


def markdown(rows, protocol, wall_time_s, tasks=TASKS):
    """Return the ablation's tables (one per task) as Markdown."""
    n = len(rows[0]['seeds'])
    lines = [
        '# Ablation of the best profile',
        '',
        f"Each variant babbles {protocol['steps']} arm steps (no tool), then its final "
        f'snapshots reach; {n} seed(s). Mean ± s.d. over seeds of the per-seed value: '
        f'mean, median and p90 of the errors, share within 5 mm, lost (beyond 50 mm) per '
        f'sequence of stops or per task of targets. Wall time {wall_time_s:.0f} s.',
    ]
    for task in tasks:
        what = ("Continuous task (the paper's: the 120 stops of a target sequence)"
                if task == 'continuous' else 'Static task (targets from uniform postures)')
        lost = 'stops' if task == 'continuous' else 'targets'
        lines += [
            '',
            f'## {what}',
            '',
            '| variant | ' + ''.join(f'{m} mean (mm) | {m} median | {m} p90 | {m} lost {lost} | '
                                     f'{m} within 5 mm | {m} neurons | '
                                     for m in katana.LEARNERS)
            + ''.join(f'{r.name} mean (mm) | {r.name} lost | ' for r in katana.REFERENCES),
            '|---|' + '---|' * (6 * len(katana.LEARNERS) + 2 * len(katana.REFERENCES)),
        ]
        for row in rows:
            cells = []
            for name in katana.LEARNERS:
                m = row[task][name]
                cells += [_mm(m['mean']), f"{1000 * m['median']['mean']:.1f}",
                          f"{1000 * m['p90']['mean']:.1f}", _count(m['lost']),
                          f"{100 * m['within']['mean']:.0f} %", f"{m['neurons']['mean']:.0f}"]
            for r in katana.REFERENCES:
                cells += [_mm(row[task][r.name]['mean']), _count(row[task][r.name]['lost'])]
            lines.append(f"| {row['variant']} | " + ' | '.join(cells) + ' |')
    lines.append('')
    return '\n'.join(lines)


def _count(cell):
    text = f"{cell['mean']:.1f}"
    if cell.get('count', 0) > 1:
        text += f" ± {cell['spread']:.1f}"
    return text


def _mm(cell):
    text = f"{1000 * cell['mean']:.1f}"
    if cell.get('count', 0) > 1:
        text += f" ± {1000 * cell['spread']:.1f}"
    return text


__all__ = ['EXTENSIONS', 'final_errors', 'MEANS', 'markdown', 'PROTOCOL', 'run', 'STATS', 'TASKS',
           'variants']
