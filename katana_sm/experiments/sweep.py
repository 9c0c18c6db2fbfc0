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
Sweeps: the paper's trade-offs as fronts over a grid of parameters and several seeds.

``katana-sm sweep katana --grid dsm.vigilance=0.002,0.005 --seeds 5 --out DIR`` runs
every point of the grid (the product of the ``--grid`` lists or, with ``--zip``, their
values taken side by side) with every seed, each run by the experiment's own code:
:func:`katana_sm.experiments.katana.run_seed` and its summaries, or the toy's
:func:`katana_sm.experiments.toy.run` and :func:`~katana_sm.experiments.toy.summary`.
A run is one independent task. The local executor hands the runs to a pool of
processes; the Dask executor submits them to the user's cluster and lets Dask place
them, move their few kilobytes of results and reschedule them when a worker is lost:
nothing here schedules or retries.

Each finished run is written atomically to ``DIR/runs/<key>.json``, ``key`` a hash of
the experiment, the run's whole configuration and its seed, so a rerun of the same
command runs only what is missing. ``DIR/sweep.json`` records what the sweep is
(experiment, profile, grid, ``--set`` values and the configuration they give); a rerun
with other parameters is refused, naming the directory and what differs, rather than
mixing results. More seeds may be asked for later: the runs already there are kept.
The fronts are written from the run files once all of them are there
(:mod:`katana_sm.experiments.sweep_outputs`).
"""

import concurrent.futures
import json
import multiprocessing
import os
import shutil
import sys
import time

from katana_sm.core.checkpoint import write_atomically
from katana_sm.core.config import as_dict, ConfigError, parse_assignments
from katana_sm.experiments.sweep_plan import (command_line, EXPERIMENTS, front_rows,
                                              grid_points, make_plan, parse_grid, point_label,
                                              run_one, Sweep)

__all__ = ['add_sweep_arguments', 'check_executor', 'cmd_sweep', 'command_line',
           'default_workers', 'EXPERIMENTS', 'execute_dask', 'execute_local', 'grid_points',
           'make_plan', 'open_directory', 'parse_grid', 'Progress', 'run_sweep', 'Sweep',
           'SweepError']

#: Version of the run files and of ``sweep.json``.
FORMAT = 1
#: How long to try to reach a Dask scheduler.
CONNECT_TIMEOUT = '20s'


class SweepError(ValueError):
    """A sweep directory, run file or executor cannot be used; the message names it."""


# -- the run directory --------------------------------------------------------------


def _write_json(path, data):
    text = json.dumps(data, indent=1, sort_keys=False) + '\n'
    write_atomically(path, lambda stream: stream.write(text.encode('utf-8')))


def _read_json(path, what):
    try:
        with open(path, encoding='utf-8') as stream:
            data = json.load(stream)
    except (OSError, ValueError) as err:
        raise SweepError(f'{path} is not a readable {what} ({err}); remove it to start '
                         'that part again') from None
    if not isinstance(data, dict) or data.get('format') != FORMAT:
        raise SweepError(f'{path} is not a {what} of this version (format {FORMAT}); '
                         'remove it to start that part again')
    return data


def manifest(plan):
    """Return what ``DIR/sweep.json`` records: everything that makes the sweep what it is."""
    sweep = plan.sweep
    return {'format': FORMAT, 'experiment': sweep.experiment, 'profile': sweep.profile_name,
            'grid': [[key, list(values)] for key, values in sweep.grid],
            'zip': bool(sweep.zipped), 'set': dict(sweep.sets), 'config': as_dict(plan.base)}


def _flat(tree, prefix=''):
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, prefix + key + '.'))
        else:
            out[prefix + key] = value
    return out


def _differences(there, here):
    """Return ``['name: X there, Y here', ...]`` between two manifests."""
    out = []
    for field in ('experiment', 'profile', 'grid', 'zip', 'set'):
        if there.get(field) != here[field]:
            out.append(f'{field} {there.get(field)!r} there, {here[field]!r} here')
    old, new = _flat(there.get('config', {})), _flat(here['config'])
    for name in sorted(set(old) | set(new)):
        if old.get(name, '(none)') != new.get(name, '(none)'):
            out.append(f'{name} {old.get(name, "(none)")!r} there, '
                       f'{new.get(name, "(none)")!r} here')
    return out


def open_directory(plan, out_dir):
    """
    Check ``out_dir`` against ``plan`` and return the runs already finished in it.

    :return: dict run key -> record.
    :raises SweepError: when ``out_dir`` holds a sweep of other parameters, or a run file
        is unreadable or not the run its name says.
    """
    path = os.path.join(out_dir, 'sweep.json')
    here = manifest(plan)
    if os.path.exists(path):
        differences = _differences(_read_json(path, 'sweep description'), here)
        if differences:
            raise SweepError(
                f'{out_dir} holds a sweep made with other parameters '
                f'({"; ".join(differences[:6])}{"; ..." if len(differences) > 6 else ""}); '
                f'use another --out, or remove {out_dir} to start again')
    done = {}
    for run in plan.runs:
        file = run_path(out_dir, run)
        if not os.path.exists(file):
            continue
        data = _read_json(file, 'run file')
        if (data.get('experiment'), data.get('seed_index'), data.get('config')) != \
                (plan.sweep.experiment, run.seed_index, as_dict(run.config)):
            raise SweepError(f'{file} is not the run its name says (another configuration '
                             'or seed); remove it to run it again')
        done[run.key] = data['record']
    return done


def run_path(out_dir, run):
    """Return the file of a finished run."""
    return os.path.join(out_dir, 'runs', run.key + '.json')


def write_run(out_dir, plan, run, record):
    """Write one finished run atomically."""
    _write_json(run_path(out_dir, run), {
        'format': FORMAT, 'experiment': plan.sweep.experiment,
        'profile': plan.sweep.profile_name, 'point': plan.points[run.point],
        'seed_index': run.seed_index, 'config': as_dict(run.config), 'record': record})


# -- executors ----------------------------------------------------------------------


def check_executor(executor, workers=None, scheduler=None):
    """
    Check the executor's options before anything runs.

    :raises ConfigError: naming the option that is wrong or missing.
    """
    if executor not in ('local', 'dask'):
        raise ConfigError('executor', f"must be 'local' or 'dask', got {executor!r}")
    if executor == 'local':
        if scheduler is not None:
            raise ConfigError('scheduler', 'is for --executor dask')
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or not 1 <= workers <= 1024):
            raise ConfigError('workers', f'must be an integer in [1, 1024], got {workers!r}')
        return
    if workers is not None:
        raise ConfigError('workers', 'is for --executor local: a Dask cluster runs on the '
                                     'workers started for it (dask worker ...)')
    if not scheduler or not str(scheduler).strip():
        raise ConfigError('scheduler', 'the Dask executor needs the address of a running '
                                       'scheduler, e.g. tcp://127.0.0.1:8786')
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ConfigError('executor', 'dask needs Dask distributed: pip install '
                                      "'dask[distributed]' (or the sweep extra, "
                                      "'katana_sm[sweep]')") from None


def default_workers():
    """Return the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def execute_local(experiment, runs, on_done, workers=None):
    """
    Run ``runs`` in a pool of processes; call ``on_done(run, record)`` as each ends.

    :param workers: processes (default: the cores available), at most one per run.
    """
    if not runs:
        return
    workers = min(workers or default_workers(), len(runs))
    # fork where there is one (as the experiment's own seeds do): no re-import per
    # process, and a script needs no __main__ guard.
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context('fork' if 'fork' in methods else 'spawn')
    pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=context)
    try:
        futures = {pool.submit(run_one, experiment, run.config, run.seed_index): run
                   for run in runs}
        for future in concurrent.futures.as_completed(futures):
            on_done(futures[future], future.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def execute_dask(experiment, runs, on_done, scheduler):
    """
    Submit ``runs`` to the Dask scheduler at ``scheduler``; ``on_done`` as each ends.

    Each run is one task whose key names its run file; Dask places it, and runs it
    again elsewhere if its worker is lost.

    :raises SweepError: when the scheduler cannot be reached.
    """
    if not runs:
        return
    from distributed import as_completed, Client
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise SweepError(f'cannot reach the Dask scheduler at {scheduler}: {err}') from None
    try:
        futures = {client.submit(run_one, experiment, run.config, run.seed_index,
                                 key=f'katana-sm-run-{run.key}'): run for run in runs}
        for future in as_completed(futures, loop=client.loop):
            on_done(futures[future], future.result())
    finally:
        client.close()


# -- progress -----------------------------------------------------------------------


def _duration(seconds):
    seconds = int(round(seconds))
    if seconds < 60:
        return f'{seconds} s'
    if seconds < 3600:
        return f'{seconds // 60} min {seconds % 60:02d} s'
    return f'{seconds // 3600} h {seconds // 60 % 60:02d} min'


class Progress:
    """
    Runs done out of the total and the time left: a bar on a terminal, lines otherwise.

    :param total: runs in the sweep.
    :param done: runs already finished before this invocation.
    :param enabled: False: silent.
    :param stream: where to write (default stderr).
    """

    def __init__(self, total, done, enabled=True, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.total, self.done, self.enabled = total, done, enabled
        self.started = time.monotonic()
        self.finished_here = 0
        self.bar = None
        if enabled and total > done and getattr(self.stream, 'isatty', lambda: False)():
            from tqdm import tqdm
            # A terminal that reports no width (some ptys) would get an empty bar.
            self.bar = tqdm(total=total, initial=done, unit='run', desc='sweep',
                            file=self.stream, ncols=shutil.get_terminal_size().columns)

    def note(self, text):
        """Write one line (above the bar on a terminal)."""
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def update(self, label, seconds):
        """Count one finished run, ``label`` taking ``seconds``."""
        self.done += 1
        self.finished_here += 1
        if self.bar is not None:
            self.bar.update(1)
            return
        elapsed = time.monotonic() - self.started
        left = (self.total - self.done) * elapsed / self.finished_here
        self.note(f'sweep: {self.done}/{self.total} runs done ({label}: {seconds:.1f} s); '
                  f'about {_duration(left)} left')

    def close(self):
        if self.bar is not None:
            self.bar.close()


# -- the sweep ----------------------------------------------------------------------


def run_sweep(sweep, out_dir, executor='local', workers=None, scheduler=None, progress=True,
              stream=None, figures=True):
    """
    Run a sweep (or finish one) and write its fronts to ``out_dir``.

    :param sweep: a :class:`Sweep`.
    :param out_dir: the sweep's directory; finished runs go to ``out_dir/runs/``.
    :param executor: ``local`` (processes) or ``dask`` (a running Dask cluster).
    :param workers: local processes (default: the cores available).
    :param scheduler: the Dask scheduler's address, e.g. ``tcp://127.0.0.1:8786``.
    :param progress: report progress on ``stream`` (default stderr).
    :param figures: draw the fronts (``front_*.png``, ``fronts.png``); without them, the
        tables only, and the figures of an earlier call are removed.
    :return: the summary (also ``summary.json``), with ``files`` written.
    :raises ConfigError: for a bad grid, parameter or executor option (nothing has run).
    :raises SweepError: for a directory of another sweep, a bad run file, an unreachable
        scheduler or a run that failed (the finished runs are kept).
    """
    # Here, not at the top: the command line's start-up need not load matplotlib.
    from katana_sm.experiments import sweep_outputs
    started = time.perf_counter()
    plan = make_plan(sweep)
    check_executor(executor, workers, scheduler)
    records = open_directory(plan, out_dir)
    todo = [run for run in plan.runs if run.key not in records]
    _write_json(os.path.join(out_dir, 'sweep.json'), manifest(plan))
    reporter = Progress(len(plan.runs), len(plan.runs) - len(todo), progress, stream)
    where = (f'{min(workers or default_workers(), max(len(todo), 1))} local process(es)'
             if executor == 'local' else f'the Dask cluster at {scheduler}')
    reporter.note(f'sweep {sweep.experiment}: {len(plan.runs)} runs ({len(plan.points)} '
                  f'grid point(s) x {sweep.seeds} seed(s)), {len(plan.runs) - len(todo)} '
                  f'already in {out_dir}, {len(todo)} to run on {where}')

    def on_done(run, record):
        write_run(out_dir, plan, run, record)
        records[run.key] = record
        label = f'{point_label(plan.points[run.point])} seed {record["seed"]}'
        reporter.update(label, record['wall_time_s'])

    runs_started = time.perf_counter()
    try:
        if executor == 'local':
            execute_local(sweep.experiment, todo, on_done, workers)
        else:
            execute_dask(sweep.experiment, todo, on_done, scheduler)
    except SweepError:
        raise
    except Exception as err:
        raise SweepError(f'a run failed ({type(err).__name__}: {err}); the '
                         f'{len(records)} finished runs are kept in '
                         f'{os.path.join(out_dir, "runs")}') from err
    finally:
        reporter.close()
    runs_time = time.perf_counter() - runs_started
    summary = sweep_outputs.summarise(plan, records, front_rows(plan, records))
    summary['executor'] = executor
    summary['runs_here'] = len(todo)
    summary['runs_time_s'] = runs_time
    summary['wall_time_s'] = time.perf_counter() - started
    summary['files'] = sweep_outputs.write_all(plan, summary, out_dir, figures)
    return summary


# -- command line -------------------------------------------------------------------


def add_sweep_arguments(parser):
    """Add the ``katana-sm sweep`` arguments to ``parser``."""
    parser.add_argument('experiment', choices=sorted(EXPERIMENTS))
    parser.add_argument('--grid', action='append', default=[], metavar='KEY=V1,V2,...',
                        help='a parameter and its values; several --grid make a product '
                             '(or, with --zip, are taken side by side)')
    parser.add_argument('--zip', action='store_true',
                        help='take the grids side by side (as many values each) instead of '
                             'every combination')
    parser.add_argument('--seeds', type=int, default=1, help='seeds per grid point')
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help='a parameter for every run, by its dotted name')
    parser.add_argument('--profile', default=None, metavar='NAME',
                        help='katana: a parameter profile, config/NAME.yaml or a params file '
                             "(default: the paper's settings)")
    parser.add_argument('--out', required=True, help='the sweep directory (resumable)')
    parser.add_argument('--executor', choices=('local', 'dask'), default='local')
    parser.add_argument('--workers', type=int, default=None,
                        help='local: processes (default: the cores available)')
    parser.add_argument('--scheduler', default=None, metavar='tcp://HOST:PORT',
                        help="dask: the address of a running 'dask scheduler'")
    parser.add_argument('--quiet', action='store_true', help='no progress')
    parser.add_argument('--no-figures', action='store_true',
                        help='write the fronts as tables only (front.csv, summary.md)')
    parser.set_defaults(func=cmd_sweep)


def cmd_sweep(args):
    """Run ``katana-sm sweep``."""
    sweep = Sweep(args.experiment, parse_grid(args.grid), args.seeds,
                  tuple(parse_assignments(args.set).items()), args.profile, args.zip)
    try:
        summary = run_sweep(sweep, args.out, args.executor, args.workers, args.scheduler,
                            progress=not args.quiet, figures=not args.no_figures)
    except SweepError as err:
        print(f'katana-sm sweep: error: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'katana-sm sweep: interrupted; the finished runs are kept in '
              f'{os.path.join(args.out, "runs")}: the same command finishes the sweep',
              file=sys.stderr)
        return 130
    with open(os.path.join(args.out, 'summary.md'), encoding='utf-8') as stream:
        print(stream.read())
    print(f"{summary['runs_here']} run(s) here; all outputs in {os.path.abspath(args.out)}")
    return 0
