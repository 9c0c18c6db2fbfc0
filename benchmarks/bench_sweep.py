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
Speed of sweeps on local processes: runs per minute, and what the sweep machinery costs.

A small sweep of the Katana protocol (static task, no tool, one evaluation at the
end, as in the README's fronts but shorter) is run three ways in one benchmark run:
its ``N`` runs as direct :func:`~katana_sm.experiments.katana.run_seed` calls in this
process (the baseline), the same ``N`` runs through :func:`run_sweep` with one worker
(a process pool, one task per run, the run's summaries, a run file each, progress),
and through :func:`run_sweep` on every core. Direct calls and one-worker sweeps
alternate in four pairs, each side going first in turn, and the overhead is the
median over the pairs of the ratio, so that a busy moment of the shared host
weighs on one pair only. The
overhead is reported for the runs (executor, summaries, run files) and for the
whole command (its figures too, a cost per sweep rather than per run), in wall time
and in CPU time (the command's and its processes'), which the other work on a
shared host disturbs less.
"""

import os
import tempfile
import time

from katana_sm.experiments import katana, sweep
import numpy as np

PROTOCOL = (('eval.protocol', 'static'), ('tool.at_step', '1000000000'))


def _cpu():
    """CPU seconds of this process and of its children that have ended."""
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def _direct(config, n):
    start, cpu = time.perf_counter(), _cpu()
    for k in range(n):
        katana.run_seed(config, k)
    return time.perf_counter() - start, _cpu() - cpu


def _swept(plan, workers):
    with tempfile.TemporaryDirectory(prefix='katana_sm_bench_sweep_') as out:
        start, cpu = time.perf_counter(), _cpu()
        summary = sweep.run_sweep(plan, out, workers=workers, progress=False)
        # The pool's processes have been joined: their CPU time is counted.
        return {'whole': time.perf_counter() - start, 'runs': summary['runs_time_s'],
                'cpu': _cpu() - cpu,
                # Executor, run files and progress: the runs phase less the runs' own time
                # in their process (each run_one, summaries included).
                'machinery': summary['runs_time_s'] - summary['run_time_s']}


def _overhead(measured, baseline):
    """Median over the pairs (each measured beside its baseline) of the excess, in %."""
    return 100.0 * (float(np.median(np.asarray(measured) / np.asarray(baseline))) - 1.0)


def run(quick=False):
    steps, n = (2000, 2) if quick else (10000, 3)
    sets = PROTOCOL + (('steps', str(steps)), ('eval.every', str(steps)))
    plan = sweep.Sweep('katana', (), n, sets)
    config = katana.make_config(dict(sets))
    direct, direct_cpu, swept = [], [], []
    for repeat in range(1 if quick else 4):
        # Alternate which goes first, so neither always meets the same moment of the host.
        order = ('direct', 'sweep') if repeat % 2 == 0 else ('sweep', 'direct')
        for what in order:
            if what == 'direct':
                wall, cpu = _direct(config, n)
                direct.append(wall)
                direct_cpu.append(cpu)
            else:
                swept.append(_swept(plan, 1))
    workers = sweep.default_workers()
    parallel = _swept(plan, workers)['whole']
    single = min(direct) / n
    case = f'{n} runs of {steps} babbling steps (static task)'

    def overhead(what):
        return _overhead([s[what] for s in swept], direct_cpu if what == 'cpu' else direct)

    return [
        {'benchmark': f'sweep, local, {workers} worker(s)', 'case': case,
         'value': 60.0 * n / parallel, 'unit': 'runs/min',
         'baseline': 60.0 / single, 'target': None},
        {'benchmark': 'sweep: one run, direct run_seed', 'case': f'{steps} babbling steps',
         'value': single, 'unit': 's', 'baseline': None, 'target': None},
        {'benchmark': 'sweep overhead, 1 worker: the runs (wall)',
         'case': case + ' vs direct calls', 'value': overhead('runs'), 'unit': '%',
         'baseline': 0.0, 'target': '< 10'},
        {'benchmark': 'sweep overhead, 1 worker: machinery alone (wall)',
         'case': 'pool, run files, progress: beyond the runs’ own time',
         'value': _overhead([d + s['machinery'] for d, s in zip(direct, swept)], direct),
         'unit': '%',
         'baseline': 0.0, 'target': '< 10'},
        {'benchmark': 'sweep overhead, 1 worker: whole command (wall)',
         'case': 'the runs + front, summaries and 3 figures', 'value': overhead('whole'),
         'unit': '%', 'baseline': 0.0, 'target': None},
        {'benchmark': 'sweep overhead, 1 worker: whole command (CPU)',
         'case': 'CPU time of the command and its processes', 'unit': '%',
         'value': overhead('cpu'), 'baseline': 0.0, 'target': None},
    ]
