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
The outputs of a sweep: ``front.csv``, ``summary.json``, ``summary.md`` and the fronts.

A front is one model's error against its recruited neurons, a point per grid point
(mean over seeds of each run's last evaluation, bars one sample s.d. either way); the
median is each run's median over targets, averaged over seeds. Each model's points
are joined in grid order: one line per model when the grids are zipped, else one
line per value of the grid keys that are not the model's own (AS's own are ``as.*``),
so a threshold sweep draws one path per model.
"""

import csv
import io
import json
import os

from katana_sm.core.config import as_dict
from katana_sm.experiments.plotting import COLOURS, ERROR_LABEL, figure, finish, NEURONS_LABEL
from katana_sm.experiments.sweep_plan import command_line, owned_keys, point_label

#: Columns of ``front.csv`` after the model and the grid keys.
FRONT_COLUMNS = ('neurons_mean', 'neurons_sd', 'error_mean', 'error_mean_sd', 'error_median',
                 'error_median_sd', 'error_unit', 'runs')


def summarise(plan, records, rows):
    """Return the JSON-ready summary of a finished sweep."""
    sweep, experiment = plan.sweep, plan.experiment
    runs = [{'point': plan.points[run.point], 'seed': records[run.key]['seed'],
             'key': run.key, 'models': records[run.key]['models'],
             'wall_time_s': records[run.key]['wall_time_s']} for run in plan.runs]
    return {
        'experiment': sweep.experiment,
        'profile': sweep.profile_name,
        'command': command_line(sweep),
        'grid': [[key, list(values)] for key, values in sweep.grid],
        'zip': bool(sweep.zipped),
        'set': dict(sweep.sets),
        'seeds': sorted({r['seed'] for r in runs}),
        'runs': len(runs),
        'error_unit': experiment.error_unit,
        'front': rows,
        'per_run': runs,
        'run_time_s': sum(r['wall_time_s'] for r in runs),
        'config': as_dict(plan.base),
    }


def front_csv(plan, rows):
    """Return ``front.csv`` as text (full precision: the same runs give the same bytes)."""
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator='\n')
    writer.writerow(('model',) + plan.sweep.keys + FRONT_COLUMNS)
    unit = plan.experiment.error_unit
    for row in rows:
        writer.writerow([row['model']] + [row['point'][k] for k in plan.sweep.keys] + [
            repr(row['neurons']['mean']), repr(row['neurons']['sd']),
            repr(row['error_mean']['mean']), repr(row['error_mean']['sd']),
            repr(row['error_median']['mean']), repr(row['error_median']['sd']), unit,
            row['runs']])
    return stream.getvalue()


def _series(plan, rows, model):
    """Return ``[(label, rows), ...]``: the model's rows, one line per foreign-key value."""
    own = owned_keys(model, plan.sweep.keys)
    lines = {}
    for row in rows:
        if row['model'] != model:
            continue
        # Zipped grids move together: one line. A product: one per value of the others.
        other = {} if plan.sweep.zipped else {k: v for k, v in row['point'].items()
                                              if k not in own}
        lines.setdefault(point_label(other) if other else '', []).append(row)
    return list(lines.items()), own


def _log_if_wide(values, set_scale):
    values = [v for v in values if v is not None]
    if values and min(values) > 0 and max(values) / min(values) > 10:
        set_scale('log')


def _draw_front(ax, plan, rows, model, label_points=True):
    scale = plan.experiment.display_scale
    colour = COLOURS.get(model, 'tab:purple')
    series, own = _series(plan, rows, model)
    if plan.sweep.keys and not own:
        # None of its parameters is swept: one point, the same at every grid point.
        r = next(r for r in rows if r['model'] == model)
        ax.errorbar([r['neurons']['mean']], [scale * r['error_mean']['mean']],
                    xerr=[r['neurons']['sd']], yerr=[scale * r['error_mean']['sd']], fmt='s',
                    color=colour, capsize=3, markersize=5, label=f'{model} mean (not swept)')
        ax.plot([r['neurons']['mean']], [scale * r['error_median']['mean']], 's',
                color=colour, markerfacecolor='none', markersize=5,
                label=f'{model} median (not swept)')
        return own
    for n, (other, line) in enumerate(series):
        x = [r['neurons']['mean'] for r in line]
        y = [scale * r['error_mean']['mean'] for r in line]
        label = f'{model} mean' + (f' ({other})' if other else '')
        if n == 0 and label_points and own:
            label += f'; points: {", ".join(own)}'
        ax.errorbar(x, y, xerr=[r['neurons']['sd'] for r in line],
                    yerr=[scale * r['error_mean']['sd'] for r in line], fmt='-o',
                    color=colour, capsize=3, markersize=4, label=label,
                    alpha=1.0 if n == 0 else 0.6)
        # A median of exact hits is 0 (or 1e-13): on a log axis it is drawn at a floor,
        # a hundredth of the smallest mean, so that it does not squash the fronts.
        floor = 0.01 * min((v for v in y if v > 0), default=1.0)
        medians = [scale * r['error_median']['mean'] for r in line]
        ax.plot(x, [max(v, floor) for v in medians], ':o', color=colour,
                markerfacecolor='none', markersize=4,
                label=(f'{model} median' + (f' (below {floor:.2g}: drawn there)'
                                            if min(medians) < floor else ''))
                if n == 0 else None)
        if label_points and n == 0:
            for r, xi, yi in zip(line, x, y):
                ax.annotate(' '.join(str(r['point'][k]) for k in own), (xi, yi),
                            textcoords='offset points', xytext=(4, 4), fontsize=7,
                            color=colour)
    return own


def _draw_reference(ax, plan, rows):
    name = plan.experiment.reference
    if name is None:
        return
    scale = plan.experiment.display_scale
    values = [scale * r['error_mean']['mean'] for r in rows if r['model'] == name]
    mean = sum(values) / len(values)
    spread = f', {min(values):.3g} to {max(values):.3g} over the points' \
        if max(values) - min(values) > 1e-9 * max(abs(mean), 1e-12) else ''
    ax.axhline(mean, color=COLOURS.get(name, 'black'), linestyle='--', linewidth=1,
               label=f'{name} {mean:.3g} {plan.experiment.display_unit}{spread}')


def _finish_front(fig, ax, plan, rows, models, path):
    scale = plan.experiment.display_scale
    shown = [r for r in rows if r['model'] in models]
    _log_if_wide([r['neurons']['mean'] for r in shown], ax.set_xscale)
    _log_if_wide([scale * r['error_mean']['mean'] for r in shown]
                 + [max(scale * r['error_median']['mean'], 1e-300) for r in shown],
                 ax.set_yscale)
    sweep = plan.sweep
    seeds = rows[0]['runs'] if rows else 0
    keys = ', '.join(sweep.keys) or 'no grid'
    unit = plan.experiment.display_unit
    ylabel = ERROR_LABEL if unit == 'mm' else f'reaching error ({unit})'
    title = (f'{" and ".join(models)}: error against neurons over {keys}\n'
             f'{sweep.experiment}, profile {sweep.profile_name}, {seeds} seed(s); bars = 1 s.d.; '
             'dotted: per-target median')
    ax.legend(fontsize=7)
    return finish(fig, ax, path, title, NEURONS_LABEL, ylabel, legend=False)


def figure_paths(plan, out_dir):
    """Return the paths :func:`write_figures` writes: one front per model, then all."""
    return ([os.path.join(out_dir, f'front_{model}.png') for model in plan.experiment.fronts]
            + [os.path.join(out_dir, 'fronts.png')])


def write_figures(plan, rows, out_dir):
    """Write one front per model with neurons, and all of them together; return paths."""
    models = plan.experiment.fronts
    *alone, together = figure_paths(plan, out_dir)
    paths = []
    for model, path in zip(models, alone):
        fig, ax = figure(figsize=(7, 4.5))
        _draw_front(ax, plan, rows, model)
        _draw_reference(ax, plan, rows)
        paths.append(_finish_front(fig, ax, plan, rows, (model,), path))
    fig, ax = figure(figsize=(7, 4.5))
    for model in models:
        _draw_front(ax, plan, rows, model)
    _draw_reference(ax, plan, rows)
    paths.append(_finish_front(fig, ax, plan, rows, models, together))
    return paths


def _cell(stats, scale=1.0, digits=1):
    text = f'{stats["mean"] * scale:.{digits}f}'
    if stats['sd']:
        text += f' ± {stats["sd"] * scale:.{digits}f}'
    return text


def summary_markdown(plan, summary):
    """Return ``summary.md``: what was swept and the table of the fronts."""
    sweep, experiment = plan.sweep, plan.experiment
    scale, unit = experiment.display_scale, experiment.display_unit
    digits = experiment.display_digits
    seeds = summary['seeds']
    how = 'side by side' if sweep.zipped else 'every combination'
    lines = [
        f'# Sweep: {sweep.experiment}, profile {sweep.profile_name}',
        '',
        f'`{summary["command"]}`',
        '',
        f'{summary["runs"]} runs: {len(plan.points)} grid point(s) ({how} of '
        f'{", ".join(sweep.keys) or "no grid"}) x {sweep.seeds} seed(s) '
        f'({seeds[0]}-{seeds[-1]}). Each run’s last evaluation; mean ± sample s.d. over '
        'seeds; the median is each run’s median over targets, averaged. '
        f'{summary["run_time_s"]:.0f} s of runs in all.',
        '',
        '| model | ' + ' | '.join(sweep.keys) + (' | ' if sweep.keys else '')
        + f'neurons | error mean ({unit}) | error median ({unit}) | runs |',
        '|---|' + '---|' * len(sweep.keys) + '---|---|---|---|',
    ]
    shown = set()
    for row in summary['front']:
        # Zipped, a model's row shows its own values only (AS's front is over as.*).
        mine = owned_keys(row['model'], sweep.keys)
        if sweep.keys and not mine:
            if row['model'] in shown:
                continue  # none of its parameters swept: one row
            shown.add(row['model'])
        own = mine if sweep.zipped or not mine else sweep.keys
        values = ''.join(f'{row["point"][k] if k in own else "·"} | ' for k in sweep.keys)
        neurons = _cell(row['neurons'], 1.0, 0 if row['neurons']['mean'] >= 100 else 1)
        lines.append(f'| {row["model"]} | {values}{neurons} | '
                     f'{_cell(row["error_mean"], scale, digits)} | '
                     f'{_cell(row["error_median"], scale, digits)} | {row["runs"]} |')
    lines.append('')
    return '\n'.join(lines)


def write_all(plan, summary, out_dir, figures=True):
    """
    Write ``front.csv``, the fronts, ``summary.json`` and ``summary.md``; return paths.

    :param figures: also draw the fronts. Without them, the figures of an earlier call
        are removed: they would no longer show ``front.csv``.
    """
    rows = summary['front']
    paths = []
    path = os.path.join(out_dir, 'front.csv')
    with open(path, 'w', encoding='utf-8', newline='') as stream:
        stream.write(front_csv(plan, rows))
    paths.append(path)
    if figures:
        paths += write_figures(plan, rows, out_dir)
    else:
        for stale in figure_paths(plan, out_dir):
            if os.path.exists(stale):
                os.unlink(stale)
    path = os.path.join(out_dir, 'summary.md')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(summary_markdown(plan, summary))
    paths.append(path)
    path = os.path.join(out_dir, 'summary.json')
    summary = dict(summary, files=paths + [path])
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=1)
    paths.append(path)
    return paths
