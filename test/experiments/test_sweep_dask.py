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
Sweeps on a real Dask cluster: ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1.

Every server binds 127.0.0.1 on a port of the system's choosing, its HTTP server
included (Dask listens on 0.0.0.0:8787 even with ``--no-dashboard`` unless told
otherwise), so the tests need no privilege and cannot meet another run's cluster.
"""

import json
import os
import signal
import subprocess
import sys
import time

from distributed import Client, get_task_stream
from katana_sm.experiments import sweep
import node_harness
import pytest

from test_sweep import run_files, tiny_sweep, TOY_SHORT

LOOPBACK = '127.0.0.1'


class _Command:
    """What :class:`node_harness.NodeProcess` starts: ``python -m dask ...``."""

    def __init__(self, args):
        self.args = list(args)

    def command(self):
        return [sys.executable, '-m', 'dask'] + self.args


def _servers():
    # Bind everything (the HTTP server too) to loopback, on free ports.
    return ['--host', LOOPBACK, '--no-dashboard', '--dashboard-address', f'{LOOPBACK}:0']


class Cluster:
    """A scheduler and its workers as child processes, and the test's own client."""

    def __init__(self, directory):
        self.directory = str(directory)
        self.processes = {}
        scheduler_file = os.path.join(self.directory, 'scheduler.json')
        self.start('scheduler', ['scheduler', '--port', '0', '--scheduler-file',
                                 scheduler_file] + _servers())
        end = time.monotonic() + 60
        while not os.path.exists(scheduler_file) or not os.path.getsize(scheduler_file):
            assert time.monotonic() < end, self.processes['scheduler'].log()
            assert self.processes['scheduler'].alive(), self.processes['scheduler'].log()
            time.sleep(0.1)
        time.sleep(0.2)  # the file is written in one go, but let it be closed
        with open(scheduler_file, encoding='utf-8') as stream:
            self.address = json.load(stream)['address']
        assert self.address.startswith(f'tcp://{LOOPBACK}:'), self.address
        self.client = Client(self.address, timeout='30s', set_as_default=False)

    def start(self, name, args):
        log = os.path.join(self.directory, f'{name}.log')
        os.makedirs(os.path.join(self.directory, name + '-space'), exist_ok=True)
        # The domain id is the node harness's business; nothing here speaks DDS.
        process = node_harness.NodeProcess(_Command(args), log, domain_id=0)
        self.processes[name] = process
        return process

    def add_worker(self, name, nanny=False):
        """Start ``dask worker`` (one thread; without a nanny unless asked)."""
        args = ['worker', self.address, '--name', name, '--nthreads', '1',
                '--nanny' if nanny else '--no-nanny', '--death-timeout', '30',
                '--local-directory', os.path.join(self.directory, name + '-space')]
        return self.start(name, args + _servers())

    def wait_for_workers(self, n):
        self.client.wait_for_workers(n, timeout=90)

    def worker_address(self, name):
        for address, info in self.client.scheduler_info(n_workers=-1)['workers'].items():
            if info.get('name') == name:
                return address
        return None

    def close(self):
        self.client.close()
        for name, process in reversed(list(self.processes.items())):
            process.stop(grace_s=5.0)


@pytest.fixture
def cluster(tmp_path):
    made = Cluster(tmp_path / 'cluster')
    try:
        yield made
    finally:
        made.close()


def sweep_command(out, scheduler, *extra):
    """The CLI of a tiny Katana sweep, as a user would type it."""
    spec = tiny_sweep()
    args = [sys.executable, '-m', 'katana_sm.cli', 'sweep', 'katana', '--seeds',
            str(spec.seeds), '--out', str(out), '--executor', 'dask', '--scheduler', scheduler,
            '--no-figures']
    args += [f'--grid={k}={",".join(v)}' for k, v in spec.grid]
    args += [f'--set={k}={v}' for k, v in spec.sets]
    return args + list(extra)


def read(path):
    with open(path, 'rb') as stream:
        return stream.read()


def records(out):
    """Every run file's record without its wall time: the numbers, keyed by file."""
    out_records = {}
    for name in run_files(out):
        with open(os.path.join(out, 'runs', name), encoding='utf-8') as stream:
            data = json.load(stream)
        data['record'].pop('wall_time_s')
        out_records[name] = data
    return out_records


def test_the_dask_executor_gives_exactly_the_numbers_of_local_processes(tmp_path, cluster):
    # One worker with the nanny, as `dask worker` starts by default, and one without.
    cluster.add_worker('with-nanny', nanny=True)
    cluster.add_worker('bare')
    cluster.wait_for_workers(2)
    local, remote = tmp_path / 'local', tmp_path / 'dask'
    sweep.run_sweep(tiny_sweep(), str(local), workers=2, progress=False, figures=False)
    with get_task_stream(client=cluster.client) as stream:
        done = subprocess.run(sweep_command(remote, cluster.address), capture_output=True,
                              text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert 'sweep: 4/4 runs done' in done.stderr  # plain lines: not a terminal
    assert read(local / 'front.csv') == read(remote / 'front.csv')
    assert records(str(local)) == records(str(remote))
    with open(remote / 'summary.json', encoding='utf-8') as summary:
        assert json.load(summary)['executor'] == 'dask'
    # The four runs were the cluster's tasks, spread over both workers.
    ran = {str(t['key']): t['worker'] for t in stream.data}
    assert sorted(ran) == sorted(f'katana-sm-run-{n[:-5]}' for n in run_files(str(remote)))
    assert set(ran.values()) == {cluster.worker_address('with-nanny'),
                                 cluster.worker_address('bare')}


def test_a_worker_killed_mid_sweep_costs_only_its_runs(tmp_path, cluster):
    cluster.add_worker('doomed')
    cluster.add_worker('survivor')
    cluster.wait_for_workers(2)
    doomed, survivor = cluster.worker_address('doomed'), cluster.worker_address('survivor')
    out = tmp_path / 'dask'
    # The toy on a short protocol: runs of about two seconds, long enough to be caught
    # running (its own protocol's take eight).
    grid = 'dsm.vigilance=0.05,0.2'  # four runs, two per worker
    command = [sys.executable, '-m', 'katana_sm.cli', 'sweep', 'toy', '--grid', grid,
               '--seeds', '2', '--out', str(out), '--executor', 'dask', '--scheduler',
               cluster.address, '--no-figures'] + [f'--set={k}={v}' for k, v in TOY_SHORT]
    with get_task_stream(client=cluster.client) as stream:
        running = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True)
        try:
            end = time.monotonic() + 120
            lost = []
            while not lost:
                assert time.monotonic() < end and running.poll() is None, 'doomed got no task'
                processing = cluster.client.processing(workers=[doomed]).get(doomed, ())
                lost = [str(k) for k in processing if str(k).startswith('katana-sm-run-')]
                time.sleep(0.02)
            cluster.processes['doomed'].signal(signal.SIGKILL)
            finished_at_kill = len(run_files(str(out))) if (out / 'runs').exists() else 0
            _, stderr = running.communicate(timeout=300)
        finally:
            if running.poll() is None:
                running.kill()
    assert running.returncode == 0, stderr
    assert finished_at_kill < 4  # it was mid-sweep
    assert len(run_files(str(out))) == 4
    # What the lost worker held was run again on the survivor: Dask rescheduled it.
    finished = {str(t['key']): t['worker'] for t in stream.data}
    assert all(finished[key] == survivor for key in lost)
    assert list(cluster.client.scheduler_info(n_workers=-1)['workers']) == [survivor]
    # And the sweep's result is complete and the same as on local processes.
    local = tmp_path / 'local'
    sweep.run_sweep(sweep.Sweep('toy', sweep.parse_grid([grid]), 2, TOY_SHORT), str(local),
                    workers=2, progress=False, figures=False)
    assert read(local / 'front.csv') == read(out / 'front.csv')
    assert records(str(local)) == records(str(out))


def test_a_sweep_resumed_on_dask_runs_only_what_is_missing(tmp_path, cluster):
    cluster.add_worker('only')
    cluster.wait_for_workers(1)
    out = tmp_path / 'out'
    sweep.run_sweep(tiny_sweep(), str(out), workers=2, progress=False, figures=False)
    front = read(out / 'front.csv')
    os.unlink(out / 'runs' / run_files(str(out))[0])
    summary = sweep.run_sweep(tiny_sweep(), str(out), executor='dask',
                              scheduler=cluster.address, progress=False, figures=False)
    assert summary['runs_here'] == 1 and read(out / 'front.csv') == front


def test_an_unreachable_scheduler_is_an_error_naming_it(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, 'CONNECT_TIMEOUT', '2s')
    address = f'tcp://{LOOPBACK}:9'  # discard: nothing listens there
    with pytest.raises(sweep.SweepError) as err:
        sweep.run_sweep(tiny_sweep(), str(tmp_path / 'out'), executor='dask', scheduler=address,
                        progress=False, figures=False)
    assert address in str(err.value)
