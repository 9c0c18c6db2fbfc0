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
What a sweep is: the experiments it can run, its grid, its runs and their fronts.

A :class:`Sweep` (experiment, grid, seeds, ``--set`` values, profile) becomes a
:class:`Plan` once every configuration is built and checked (:func:`make_plan`):
nothing runs before that. A run is one seed of one grid point; :func:`run_one` runs
it with the experiment's own code and returns a small JSON-ready record, the same
wherever it runs. :func:`front_rows` aggregates the records over seeds.
"""

import dataclasses
import hashlib
import itertools
import json
import time
import typing

from katana_sm.core.config import as_dict, ConfigError
from katana_sm.core.metrics import mean_spread
from katana_sm.core.strategies import strategy, UnknownStrategy
from katana_sm.experiments import katana, toy


@dataclasses.dataclass(frozen=True)
class Experiment:
    """
    What a sweep needs to know of an experiment.

    :param name: ``katana`` or ``toy``.
    :param models: every model a run reports, in report order.
    :param fronts: the models with neurons: one front each.
    :param reference: a model drawn as a line beside the fronts (None: none).
    :param error_unit: unit of the errors in the run files and ``front.csv``.
    :param display_scale: factor from ``error_unit`` to the unit of figures and tables.
    :param display_unit: that unit.
    :param display_digits: decimals of the errors in ``summary.md``.
    """

    name: str
    models: typing.Tuple[str, ...]
    fronts: typing.Tuple[str, ...]
    reference: typing.Optional[str]
    error_unit: str
    display_scale: float
    display_unit: str
    display_digits: int


EXPERIMENTS = {
    'katana': Experiment('katana', katana.MODELS, katana.LEARNERS, 'oracle', 'm', 1000.0,
                         'mm', 1),
    'toy': Experiment('toy', ('AS', 'DSM', 'RL', 'random walk'), ('AS', 'DSM'), None,
                      'toy unit', 1.0, 'toy unit', 4),
}


def make_config(experiment, overrides=None, profile=None):
    """
    Return the configuration of one run of ``experiment``.

    :raises ConfigError: naming an unknown key, a bad value or a profile the experiment
        does not take.
    """
    if experiment == 'katana':
        return katana.make_config(overrides, profile)
    if experiment == 'toy':
        return toy.make_config(overrides, profile)
    raise ConfigError('experiment', f'must be one of {sorted(EXPERIMENTS)}, got {experiment!r}')


def _katana_record(config, seed_index):
    result = katana.run_seed(config, seed_index)
    summary = katana.seed_summary(result, config)
    models = {name: {'neurons': summary[name]['neurons_final'],
                     'error_mean': summary[name]['error_final_m'],
                     'error_median': summary[name]['median_final_m'],
                     'error_p90': summary[name]['p90_final_m']} for name in katana.MODELS}
    return {'seed': result['seed'], 'models': models, 'summary': summary,
            'curves': katana.curves(result, config)}


def _toy_record(config, seed_index):
    config = dataclasses.replace(config, seed=config.seed + seed_index)
    summary = toy.summary(toy.run(config), config)
    reported = summary['models']
    errors = {'AS': reported['AS']['reach_error'], 'DSM': reported['DSM']['reach_error'],
              'RL': reported['RL']['reach_error'],
              'random walk': reported['RL']['random_walk_error']}
    models = {name: {'neurons': reported[name]['neurons'] if name in ('AS', 'DSM') else 0,
                     'error_mean': e['mean'], 'error_median': e['median'],
                     'error_p90': e['p90']} for name, e in errors.items()}
    return {'seed': config.seed, 'models': models, 'summary': summary}


def run_one(experiment, config, seed_index):
    """
    Run one seed of one grid point: the task every executor runs.

    :param experiment: ``katana`` or ``toy``.
    :param config: the run's configuration (from :func:`make_config`).
    :param seed_index: the run's seed is ``config.seed + seed_index``.
    :return: a JSON-ready record: ``seed``, ``models`` (per model ``neurons``,
        ``error_mean``, ``error_median``, ``error_p90`` of the last evaluation), the
        experiment's own per-seed ``summary`` (and ``curves`` for the Katana) and
        ``wall_time_s``.
    """
    started = time.perf_counter()
    record = (_katana_record if experiment == 'katana' else _toy_record)(config, seed_index)
    record['wall_time_s'] = time.perf_counter() - started
    return _plain(record)


def _plain(value):
    """Return ``value`` with numpy scalars and tuples made JSON's own types."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, 'item') and callable(value.item):  # numpy scalar
        return value.item()
    return value


# -- the plan -----------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Sweep:
    """
    What to sweep.

    :param experiment: ``katana`` or ``toy``.
    :param grid: ``((key, (value, ...)), ...)``, values as given on the command line.
    :param seeds: seeds per grid point (seed ``k`` is the base seed + ``k``).
    :param sets: ``((key, value), ...)`` applied to every run.
    :param profile: a profile name or params file (None: the paper's).
    :param zipped: take the grids' values side by side instead of their product.
    """

    experiment: str
    grid: typing.Tuple[typing.Tuple[str, typing.Tuple[str, ...]], ...] = ()
    seeds: int = 1
    sets: typing.Tuple[typing.Tuple[str, str], ...] = ()
    profile: typing.Optional[str] = None
    zipped: bool = False

    @property
    def keys(self):
        return tuple(key for key, _ in self.grid)

    @property
    def profile_name(self):
        return 'paper' if self.profile is None else str(self.profile)


@dataclasses.dataclass(frozen=True)
class Run:
    """One seed of one grid point."""

    point: int
    seed_index: int
    key: str
    config: object


@dataclasses.dataclass(frozen=True)
class Plan:
    """A checked sweep: its base configuration, its grid points and its runs."""

    sweep: Sweep
    base: object
    points: typing.Tuple[typing.Dict[str, str], ...]
    runs: typing.Tuple[Run, ...]

    @property
    def experiment(self):
        return EXPERIMENTS[self.sweep.experiment]


def parse_grid(items):
    """
    Parse ``['dsm.vigilance=0.002,0.005', ...]`` into ``((key, (values...)), ...)``.

    :raises ConfigError: for an item without ``=``, an empty or repeated value, or a key
        given twice.
    """
    grid = []
    for item in items or ():
        key, sep, text = item.partition('=')
        key = key.strip()
        if not sep or not key:
            raise ConfigError(item, "expected key=v1,v2,..., e.g. 'dsm.vigilance=0.002,0.005'")
        values = tuple(v.strip() for v in text.split(','))
        if not all(values):
            raise ConfigError(key, f'a grid needs values separated by commas, got {text!r}')
        repeated = sorted({v for v in values if values.count(v) > 1})
        if repeated:
            raise ConfigError(key, f'value {repeated[0]!r} is given twice in its grid')
        if key in (k for k, _ in grid):
            raise ConfigError(key, 'is given by two --grid options')
        grid.append((key, values))
    return tuple(grid)


def grid_points(sweep):
    """
    Return the grid points of ``sweep``, each a dict ``{key: value}``, in order.

    :raises ConfigError: when ``zipped`` grids have different lengths.
    """
    keys = sweep.keys
    columns = [values for _, values in sweep.grid]
    if sweep.zipped and len({len(c) for c in columns}) > 1:
        lengths = ', '.join(f'{k} {len(c)}' for k, c in zip(keys, columns))
        raise ConfigError(keys[0], f'--zip takes the grids side by side, so they need as '
                                   f'many values each (here: {lengths})')
    # No grid at all: one point, the base configuration (a sweep over seeds alone).
    rows = zip(*columns) if sweep.zipped and columns else itertools.product(*columns)
    return tuple(dict(zip(keys, row)) for row in rows)


def point_label(point):
    """Return ``'a=1 b=2'`` for a grid point (``'defaults'`` for the empty one)."""
    return ' '.join(f'{k}={v}' for k, v in point.items()) or 'defaults'


def run_key(experiment, config, seed_index):
    """Return the name of a run's file: a hash of everything its result depends on."""
    text = json.dumps({'experiment': experiment, 'config': as_dict(config),
                       'seed_index': int(seed_index)}, sort_keys=True)
    return hashlib.sha256(text.encode('utf-8')).hexdigest()[:20]


def make_plan(sweep):
    """
    Check every part of ``sweep`` and build its configurations, before anything runs.

    :return: a :class:`Plan`.
    :raises ConfigError: naming the key (and the grid point) that is wrong.
    """
    if sweep.experiment not in EXPERIMENTS:
        raise ConfigError('experiment', f'must be one of {sorted(EXPERIMENTS)}, got '
                                        f'{sweep.experiment!r}')
    if isinstance(sweep.seeds, bool) or not isinstance(sweep.seeds, int) or sweep.seeds < 1:
        raise ConfigError('seeds', f'must be an integer >= 1, got {sweep.seeds!r}')
    sets = dict(sweep.sets)
    for key in sweep.keys:
        if key in sets:
            raise ConfigError(key, 'is given by both --grid and --set')
    base = make_config(sweep.experiment, sets, sweep.profile)
    points = grid_points(sweep)
    configs = []
    for point in points:
        try:
            config = make_config(sweep.experiment, {**sets, **point}, sweep.profile)
        except ConfigError as err:
            raise ConfigError(err.key, f'{err.message} (grid point {point_label(point)})') \
                from None
        for other, seen in zip(points, configs):
            if seen == config:
                raise ConfigError(sweep.keys[0], f'grid points {point_label(other)} and '
                                                 f'{point_label(point)} are the same run')
        configs.append(config)
    runs = tuple(Run(i, k, run_key(sweep.experiment, config, k), config)
                 for i, config in enumerate(configs) for k in range(sweep.seeds))
    return Plan(sweep, base, points, runs)


# -- the fronts -----------------------------------------------------------------


def _stats(values):
    out = mean_spread(values)
    return {'mean': out['mean'], 'sd': out['spread']}


def owned_keys(model, keys):
    """
    Return the grid keys of ``model``'s own parameters (``as.*`` for AS).

    A strategy none of whose parameters is swept owns none (its runs are the same at
    every point, COMBINED's under ``as.*`` and ``dsm.*``); a model that is not a strategy
    (a reference, which may follow a strategy's stream) owns them all.
    """
    try:
        group = strategy(model).group
    except UnknownStrategy:
        return tuple(keys)
    return tuple(k for k in keys if k.split('.')[0] == group)


def front_rows(plan, records):
    """
    Aggregate the runs over seeds: one row per model and grid point, model by model.

    :param records: dict run key -> record of every run of ``plan``.
    :return: list of dicts ``model``, ``point`` (its values), ``neurons``, ``error_mean``,
        ``error_median`` (each ``{'mean', 'sd'}`` over seeds; ``error_median`` is each
        run's median over targets), ``runs`` and ``seeds``.
    """
    by_point = {}
    for run in plan.runs:
        by_point.setdefault(run.point, []).append(records[run.key])
    rows = []
    for model in plan.experiment.models:
        for i, point in enumerate(plan.points):
            got = [r['models'][model] for r in by_point[i]]
            rows.append({'model': model, 'point': dict(point),
                         'neurons': _stats([g['neurons'] for g in got]),
                         'error_mean': _stats([g['error_mean'] for g in got]),
                         'error_median': _stats([g['error_median'] for g in got]),
                         'runs': len(got), 'seeds': [r['seed'] for r in by_point[i]]})
    return rows


def command_line(sweep):
    """Return the ``katana-sm sweep`` command that makes ``sweep`` (without --out)."""
    parts = ['katana-sm', 'sweep', sweep.experiment]
    if sweep.zipped:
        parts.append('--zip')
    parts += [f'--grid {key}={",".join(values)}' for key, values in sweep.grid]
    parts.append(f'--seeds {sweep.seeds}')
    parts += [f'--set {key}={value}' for key, value in sweep.sets]
    if sweep.profile is not None:
        parts.append(f'--profile {sweep.profile}')
    return ' '.join(parts)
