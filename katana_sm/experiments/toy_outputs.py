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

"""Figures 4a, 4b, 4c and 5, CSV data and summaries of the 1-DOF experiment."""

import csv
import json
import os

from katana_sm.experiments.plotting import COLOURS, figure, save
import numpy as np


def _write_csv(path, header, rows):
    with open(path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)


def write_figures(result, out_dir):
    """Write the PNG figures; return their paths."""
    trace = result['trace']
    paths = []
    for key, model, label in (('as_encoded', 'AS', 'fig4a'), ('dsm_predicted', 'DSM', 'fig4b')):
        fig, ax = figure(figsize=(7, 3))
        ax.plot(trace['t'], trace['x'], 'k--', label='real position')
        ax.plot(trace['t'], trace[key], color=COLOURS[model],
                label='encoded by ' + model + (' (winner prototype)' if model == 'AS'
                                               else ' (integrated prediction)'))
        ax.set_xlabel('babbling step')
        ax.set_ylabel('x (visual unit)')
        ax.set_title(f'{label[3:]}) sensor position encoded by {model}')
        ax.legend(loc='upper right', fontsize=8)
        path = os.path.join(out_dir, label + '.png')
        save(fig, path)
        paths.append(path)

    fig, ax = figure(figsize=(7, 3))
    ax.step(trace['t'], trace['as_neurons'], where='post', color=COLOURS['AS'], label='AS')
    ax.step(trace['t'], trace['dsm_neurons'], where='post', color=COLOURS['DSM'], label='DSM')
    ax.set_xlabel('babbling step')
    ax.set_ylabel('recruited neurons')
    ax.set_title('4c) recruited neurons')
    ax.legend()
    path = os.path.join(out_dir, 'fig4c.png')
    save(fig, path)
    paths.append(path)

    laws = result['laws']
    n = max(1, len(laws))
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = figure(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    grid = result['law_grid']
    body = result['body']
    true = body.true_slope(grid[:, None])
    for j, ax in enumerate(axes.ravel()):
        if j >= len(laws):
            ax.axis('off')
            continue
        ax.plot(grid, true, 'k--', lw=1, label='true law')
        ax.plot(grid, laws[j], color=COLOURS['DSM'], label='learned law')
        for prev in result['recruitments'][:j]:
            ax.axvline(prev['theta'], color='black', lw=1.5)
        ax.axvline(result['recruitments'][j]['theta'], color='red', lw=1.5)
        ax.set_title(f'after recruitment {j + 1}', fontsize=9)
        ax.set_xlabel('theta')
        ax.set_ylim(-0.1, 2.0)
        if j % cols == 0:
            ax.set_ylabel('predicted dx per unit theta')
    axes.ravel()[0].legend(fontsize=7, loc='upper left')
    path = os.path.join(out_dir, 'fig5.png')
    save(fig, path)
    paths.append(path)

    counts = result['counts']
    fig, ax = figure(figsize=(5, 3))
    values = sorted(counts['AS'])
    ax.plot(values, [counts['AS'][v] for v in values], 'o-', color=COLOURS['AS'],
            label='AS (granularity 1 - vigilance)')
    ax.plot(values, [counts['DSM'][v] for v in values], 'o-', color=COLOURS['DSM'],
            label='DSM (prediction-error threshold)')
    ax.set_xlabel('threshold (visual unit)')
    ax.set_ylabel('recruited neurons')
    ax.set_title('neurons vs threshold')
    ax.legend(fontsize=8)
    path = os.path.join(out_dir, 'fig_thresholds.png')
    save(fig, path)
    paths.append(path)
    return paths


def write_data(result, out_dir):
    """Write the figures' data as CSV; return the paths."""
    trace = result['trace']
    keys = ('t', 'theta', 'x', 'command', 'as_encoded', 'dsm_predicted', 'as_neurons',
            'dsm_neurons')
    path4 = os.path.join(out_dir, 'fig4.csv')
    _write_csv(path4, keys, zip(*(trace[k].tolist() for k in keys)))
    path5 = os.path.join(out_dir, 'fig5.csv')
    rows = [(j + 1, rec['theta'], float(th), float(v))
            for j, (rec, law) in enumerate(zip(result['recruitments'], result['laws']))
            for th, v in zip(result['law_grid'], law)]
    _write_csv(path5, ('recruitment', 'recruited_at_theta', 'theta', 'learned_slope'), rows)
    counts = result['counts']
    patht = os.path.join(out_dir, 'thresholds.csv')
    rows = [(v, counts['AS'][v], counts['DSM'][v]) for v in sorted(counts['AS'])]
    _write_csv(patht, ('threshold', 'as_neurons', 'dsm_neurons'), rows)
    return [path4, path5, patht]


def markdown(summary):
    """Return the summary as a Markdown report."""
    m = summary['models']
    lines = [
        '# 1-DOF experiment (Braud, Pitti & Gaussier 2015, figs. 4-5)',
        '',
        f"seed {summary['seed']}, {summary['babbling_steps']} babbling steps",
        '',
        '| model | neurons | reach error mean | median | p90 |',
        '|---|---|---|---|---|',
    ]
    for name, extra in (('AS', m['AS']['neurons']), ('DSM', m['DSM']['neurons']),
                        ('RL', '-')):
        e = m[name]['reach_error']
        lines.append(f"| {name} | {extra} | {e['mean']:.4f} | {e['median']:.4f} | "
                     f"{e['p90']:.4f} |")
    e = m['RL']['random_walk_error']
    lines.append(f"| random walk | - | {e['mean']:.4f} | {e['median']:.4f} | {e['p90']:.4f} |")
    dsm = m['DSM']
    lines += [
        '',
        f"DSM first recruitment at x = {dsm['first_recruit_x']:.3f}; learned slopes "
        f"{dsm['slopes'][0]:.3f} (theta < 0.5) and {dsm['slopes'][1]:.3f} (theta > 0.5).",
        f"AS last recruitment at step {m['AS']['last_recruit_step']} "
        f"(the first sweep ends at step {m['AS']['first_sweep_steps'] - 1}).",
        '',
        '| threshold | AS neurons (granularity) | DSM neurons (vigilance) |',
        '|---|---|---|',
    ]
    for key in m['AS']['neurons_by_granularity']:
        lines.append(f"| {key} | {m['AS']['neurons_by_granularity'][key]} | "
                     f"{dsm['neurons_by_vigilance'][key]} |")
    lines += ['', '| DSM LMS rate | DSM neurons |', '|---|---|']
    for key, value in dsm['neurons_by_lms_rate'].items():
        lines.append(f'| {key} | {value} |')
    return '\n'.join(lines) + '\n'


def write_summary(summary, out_dir):
    """Write ``summary.json`` and ``summary.md``; return their paths."""
    pj = os.path.join(out_dir, 'summary.json')
    with open(pj, 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=2)
    pm = os.path.join(out_dir, 'summary.md')
    with open(pm, 'w', encoding='utf-8') as stream:
        stream.write(markdown(summary))
    return [pj, pm]
