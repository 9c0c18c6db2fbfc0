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

"""Sweeps on local processes: the plan, refused grids, the outputs, resuming, progress."""

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time

from katana_sm import cli
from katana_sm.core.checkpoint import write_atomically
from katana_sm.core.config import ConfigError
from katana_sm.experiments import katana, sweep, toy
import numpy as np
import pytest

#: A Katana protocol of a few hundred steps, with the tool, on the static task (the
#: continuous task, built for every run, made short too).
TINY = (('steps', '300'), ('eval.every', '150'), ('eval.protocol', 'static'),
        ('eval.static_targets', '10'), ('eval.static_steps', '40'), ('tool.at_step', '200'),
        ('eval.iterations', '400'), ('eval.stops', '4'))
#: The toy with a short reaching test.
TOY_SHORT = (('reach.targets', '8'), ('reach.max_steps', '60'))

PROFILE = """\
/dsm/dsm_controller:
  ros__parameters:
    dsm:
      select: exhaustive
/as/as_controller:
  ros__parameters:
    as:
      vigilance: 0.97
"""


def tiny_sweep(grid=(('dsm.vigilance', ('0.005', '0.02')),), seeds=2, **kwargs):
    return sweep.Sweep('katana', grid, seeds, TINY, **kwargs)


def read_csv(path):
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


def run_files(out):
    """The finished runs' files (a write cut short leaves a hidden temporary, not one)."""
    return sorted(f for f in os.listdir(os.path.join(out, 'runs'))
                  if f.endswith('.json') and not f.startswith('.'))


# -- refused before anything runs --------------------------------------------------------


@pytest.mark.parametrize('items, key, words', [
    (['dsm.vigilence=0.1,0.2'], 'dsm.vigilence', 'unknown parameter'),
    (['dsm.vigilance=0.1,abc'], 'dsm.vigilance', "'abc'"),
    (['dsm.vigilance=0.1,-1'], 'dsm.vigilance', '-1'),
    (['eval.measure=stop_end,sideways'], 'eval.measure', 'sideways'),
    (['dsm.vigilance=0.1,'], 'dsm.vigilance', 'separated by commas'),
    (['dsm.vigilance'], 'dsm.vigilance', 'expected key=v1,v2'),
    (['dsm.vigilance=0.1,0.1'], 'dsm.vigilance', 'twice'),
    (['dsm.vigilance=0.1', 'dsm.vigilance=0.2'], 'dsm.vigilance', 'two --grid'),
    (['dsm.vigilance=0.1,0.10'], 'dsm.vigilance', 'same run'),
    (['eval.hold_fraction=0.5,1'], 'eval.hold_fraction', 'grid point eval.hold_fraction=1'),
])
def test_a_bad_grid_is_refused_naming_its_key_before_anything_runs(tmp_path, items, key,
                                                                   words):
    out = tmp_path / 'out'
    with pytest.raises(ConfigError) as err:
        grid = sweep.parse_grid(items)
        sweep.run_sweep(sweep.Sweep('katana', grid, 1, TINY), str(out), progress=False,
                        figures=False)
    assert err.value.key == key
    assert words in str(err.value)
    assert not out.exists()


@pytest.mark.parametrize('make, key', [
    (lambda: tiny_sweep(seeds=0), 'seeds'),
    (lambda: sweep.Sweep('katana', (('dsm.vigilance', ('0.1',)),), 1,
                         (('dsm.vigilance', '0.2'),)), 'dsm.vigilance'),
    (lambda: sweep.Sweep('katana', (('as.vigilance', ('0.9', '0.95')),
                                    ('dsm.vigilance', ('0.1',))), 1, zipped=True),
     'as.vigilance'),
    (lambda: sweep.Sweep('toy', (), 1, profile='paper'), 'profile'),
    (lambda: sweep.Sweep('katana', (), 1, profile='no_such_profile'), 'profile'),
    (lambda: sweep.Sweep('katana', (), 1, (('dsm.nope', '1'),)), 'dsm.nope'),
    (lambda: sweep.Sweep('arm', (), 1), 'experiment'),
])
def test_bad_seeds_sets_zips_and_profiles_are_refused_naming_them(tmp_path, make, key):
    with pytest.raises(ConfigError) as err:
        sweep.run_sweep(make(), str(tmp_path / 'out'), progress=False, figures=False)
    assert err.value.key == key
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('options, key', [
    ({'executor': 'dask'}, 'scheduler'),
    ({'executor': 'dask', 'scheduler': 'tcp://127.0.0.1:8786', 'workers': 2}, 'workers'),
    ({'executor': 'local', 'scheduler': 'tcp://127.0.0.1:8786'}, 'scheduler'),
    ({'executor': 'local', 'workers': 0}, 'workers'),
    ({'executor': 'slurm'}, 'executor'),
])
def test_executor_options_are_checked_before_anything_runs(tmp_path, options, key):
    with pytest.raises(ConfigError) as err:
        sweep.run_sweep(tiny_sweep(), str(tmp_path / 'out'), progress=False, figures=False,
                        **options)
    assert err.value.key == key
    assert not (tmp_path / 'out').exists()


def test_the_command_line_names_the_bad_key_and_exits_2(tmp_path, capsys):
    code = cli.main(['sweep', 'katana', '--grid', 'dsm.vigilence=0.1,0.2', '--seeds', '2',
                     '--out', str(tmp_path / 'out')])
    assert code == 2
    assert 'dsm.vigilence' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_zipped_grids_pair_their_values_and_a_product_crosses_them():
    grid = sweep.parse_grid(['as.vigilance=0.9,0.95', 'dsm.vigilance=0.01,0.02'])
    zipped = sweep.grid_points(sweep.Sweep('katana', grid, zipped=True))
    crossed = sweep.grid_points(sweep.Sweep('katana', grid))
    assert zipped == ({'as.vigilance': '0.9', 'dsm.vigilance': '0.01'},
                      {'as.vigilance': '0.95', 'dsm.vigilance': '0.02'})
    assert len(crossed) == 4 and crossed[1] == {'as.vigilance': '0.9', 'dsm.vigilance': '0.02'}
    assert sweep.grid_points(sweep.Sweep('katana')) == ({},)
    assert sweep.grid_points(sweep.Sweep('katana', zipped=True)) == ({},)


# -- the runs and the fronts ------------------------------------------------------------


def test_each_run_is_the_experiments_own_run_and_the_front_aggregates_the_seeds(tmp_path):
    out = str(tmp_path / 'out')
    summary = sweep.run_sweep(tiny_sweep(), out, workers=2, progress=False, figures=False)
    assert summary['runs'] == 4 and summary['runs_here'] == 4 and len(run_files(out)) == 4
    rows = read_csv(os.path.join(out, 'front.csv'))
    assert [r['model'] for r in rows] == [m for m in katana.MODELS for _ in range(2)]
    assert rows[0]['dsm.vigilance'] == '0.005' and rows[0]['error_unit'] == 'm'
    for value in ('0.005', '0.02'):
        config = katana.make_config(dict(TINY, **{'dsm.vigilance': value}))
        direct = [katana.seed_summary(katana.run_seed(config, k), config) for k in (0, 1)]
        for name in ('AS', 'DSM', 'oracle'):
            row = next(r for r in rows if r['model'] == name and r['dsm.vigilance'] == value)
            neurons = [d[name]['neurons_final'] for d in direct]
            errors = [d[name]['error_final_m'] for d in direct]
            medians = [d[name]['median_final_m'] for d in direct]
            assert float(row['neurons_mean']) == pytest.approx(np.mean(neurons), rel=1e-12)
            assert float(row['neurons_sd']) == pytest.approx(np.std(neurons, ddof=1), abs=1e-9)
            assert float(row['error_mean']) == pytest.approx(np.mean(errors), rel=1e-12)
            assert float(row['error_mean_sd']) == pytest.approx(np.std(errors, ddof=1),
                                                                rel=1e-9, abs=1e-15)
            assert float(row['error_median']) == pytest.approx(np.mean(medians), rel=1e-12)
            assert int(row['runs']) == 2
    # A DSM threshold ten times coarser recruits fewer laws: the grid reached the model.
    dsm = {r['dsm.vigilance']: float(r['neurons_mean']) for r in rows if r['model'] == 'DSM'}
    assert dsm['0.02'] < dsm['0.005']


def test_the_outputs_are_written_and_record_the_profile(tmp_path):
    out = str(tmp_path / 'out')
    summary = sweep.run_sweep(tiny_sweep(seeds=1), out, workers=1, progress=False)
    names = set(os.listdir(out))
    assert {'front.csv', 'summary.json', 'summary.md', 'sweep.json', 'front_AS.png',
            'front_DSM.png', 'fronts.png', 'runs'} <= names
    for name in ('front_AS.png', 'front_DSM.png', 'fronts.png'):
        with open(os.path.join(out, name), 'rb') as stream:
            assert stream.read(8) == b'\x89PNG\r\n\x1a\n'
    with open(os.path.join(out, 'summary.json'), encoding='utf-8') as stream:
        written = json.load(stream)
    assert written['profile'] == 'paper' and written['front'] == summary['front']
    assert written['command'].startswith('katana-sm sweep katana --grid dsm.vigilance=0.005,0.02')
    text = open(os.path.join(out, 'summary.md'), encoding='utf-8').read()
    assert 'profile paper' in text and '| DSM | 0.02 |' in text
    # A strategy none of whose parameters is swept has one row, the same at every point.
    for name in ('AS', 'RL', 'COMBINED'):
        assert text.count(f'| {name} |') == 1 and f'| {name} | · |' in text, (name, text)
    assert text.count('| DSM |') == 2


def test_without_figures_the_tables_are_written_and_earlier_figures_removed(tmp_path, capsys):
    out = str(tmp_path / 'out')
    sweep.run_sweep(tiny_sweep(seeds=1), out, workers=1, progress=False)
    with open(os.path.join(out, 'front.csv'), 'rb') as stream:
        front = stream.read()
    assert os.path.exists(os.path.join(out, 'fronts.png'))
    code = cli.main(['sweep', 'katana', '--grid', 'dsm.vigilance=0.005,0.02', '--seeds', '1',
                     '--out', out, '--quiet', '--no-figures']
                    + [f'--set={k}={v}' for k, v in TINY])
    assert code == 0 and '0 run(s) here' in capsys.readouterr().out
    # They would no longer show front.csv, were it to change: gone, and none listed.
    assert not [name for name in os.listdir(out) if name.endswith('.png')]
    with open(os.path.join(out, 'front.csv'), 'rb') as stream:
        assert stream.read() == front
    with open(os.path.join(out, 'summary.json'), encoding='utf-8') as stream:
        files = json.load(stream)['files']
    assert files and not [f for f in files if f.endswith('.png')]


def test_the_toy_sweeps_through_its_own_run_and_summary(tmp_path):
    out = str(tmp_path / 'out')
    grid = sweep.parse_grid(['as.vigilance=0.95,0.8', 'dsm.vigilance=0.05,0.2'])
    plan = sweep.Sweep('toy', grid, 2, TOY_SHORT, zipped=True)
    sweep.run_sweep(plan, out, workers=2, progress=False, figures=False)
    rows = {(r['model'], r['as.vigilance']): r for r in read_csv(os.path.join(out, 'front.csv'))}
    for as_value, dsm_value in (('0.95', '0.05'), ('0.8', '0.2')):
        config = toy.make_config(dict(TOY_SHORT, **{'as.vigilance': as_value,
                                                    'dsm.vigilance': dsm_value}))
        report = [toy.summary(toy.run(c), c) for c in
                  (config, toy.make_config(dict(TOY_SHORT, seed='1', **{
                      'as.vigilance': as_value, 'dsm.vigilance': dsm_value})))]
        for name in ('AS', 'DSM'):
            row = rows[(name, as_value)]
            assert float(row['neurons_mean']) == report[0]['models'][name]['neurons']
            assert float(row['error_mean']) == pytest.approx(np.mean(
                [r['models'][name]['reach_error']['mean'] for r in report]), rel=1e-12)
    # The paper's 1-DOF shape: AS's count follows its vigilance.
    assert float(rows[('AS', '0.95')]['neurons_mean']) > float(rows[('AS', '0.8')]['neurons_mean'])


def test_one_or_two_workers_give_the_same_bytes(tmp_path):
    one, two = str(tmp_path / 'one'), str(tmp_path / 'two')
    sweep.run_sweep(tiny_sweep(), one, workers=1, progress=False, figures=False)
    sweep.run_sweep(tiny_sweep(), two, workers=2, progress=False, figures=False)
    with open(os.path.join(one, 'front.csv'), 'rb') as a, \
            open(os.path.join(two, 'front.csv'), 'rb') as b:
        assert a.read() == b.read()


# -- resuming and refusing other directories ----------------------------------------------


def test_a_rerun_runs_only_what_is_missing_and_gives_the_same_front(tmp_path):
    out = str(tmp_path / 'out')
    sweep.run_sweep(tiny_sweep(), out, workers=2, progress=False, figures=False)
    with open(os.path.join(out, 'front.csv'), 'rb') as stream:
        front = stream.read()
    files = run_files(out)
    os.unlink(os.path.join(out, 'runs', files[1]))  # as if the sweep had been killed
    kept = {f: os.stat(os.path.join(out, 'runs', f)).st_mtime_ns for f in files if f != files[1]}
    summary = sweep.run_sweep(tiny_sweep(), out, workers=2, progress=False, figures=False)
    assert summary['runs_here'] == 1 and run_files(out) == files
    assert {f: os.stat(os.path.join(out, 'runs', f)).st_mtime_ns for f in kept} == kept
    with open(os.path.join(out, 'front.csv'), 'rb') as stream:
        assert stream.read() == front
    assert sweep.run_sweep(tiny_sweep(), out, progress=False, figures=False)['runs_here'] == 0
    # More seeds later: only the new ones run.
    again = sweep.run_sweep(tiny_sweep(seeds=3), out, progress=False, figures=False)
    assert again['runs_here'] == 2


@pytest.fixture(scope='module')
def uninterrupted_front(tmp_path_factory):
    """The front of the 8 seeds the killed sweeps run, from a sweep left alone (once)."""
    clean = str(tmp_path_factory.mktemp('clean'))
    sweep.run_sweep(tiny_sweep(grid=(), seeds=8), clean, workers=2, progress=False, figures=False)
    with open(os.path.join(clean, 'front.csv'), 'rb') as stream:
        return stream.read()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGKILL])
def test_a_sweep_killed_midway_is_finished_by_the_same_command(tmp_path, signum,
                                                               uninterrupted_front):
    out = str(tmp_path / 'out')
    command = [sys.executable, '-m', 'katana_sm.cli', 'sweep', 'katana', '--seeds', '8',
               '--out', out, '--workers', '1', '--no-figures']
    command += [f'--set={k}={v}' for k, v in TINY]
    # Ctrl-C as at a terminal: a run in the background of a shell (make test's niced
    # pass) ignores SIGINT, and the sweep would inherit that and finish every run.
    running = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, process_group=0,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        end = time.monotonic() + 120
        while not os.path.isdir(os.path.join(out, 'runs')) or len(run_files(out)) < 2:
            assert running.poll() is None and time.monotonic() < end, running.stderr.read()
            time.sleep(0.01)
        os.killpg(running.pid, signum)  # the command and its pool, as Ctrl-C or kill -9 do
        _, stderr = running.communicate(timeout=60)
    finally:
        if running.poll() is None:
            os.killpg(running.pid, signal.SIGKILL)
    done = len(run_files(out))
    assert done < 8, 'the sweep ended before it was killed'
    if signum == signal.SIGINT:
        assert running.returncode == 130 and 'the same command finishes the sweep' in stderr
    finished = subprocess.run(command + ['--quiet'], capture_output=True, text=True,
                              timeout=300)
    assert finished.returncode == 0, finished.stderr
    assert f'{8 - done} run(s) here' in finished.stdout and len(run_files(out)) == 8
    with open(os.path.join(out, 'front.csv'), 'rb') as stream:
        assert stream.read() == uninterrupted_front


def test_a_failed_run_stops_the_sweep_and_keeps_the_finished_runs(tmp_path, monkeypatch):
    real = katana.run_seed

    def fail_second_seed(config, seed_index=0, progress=None):
        if seed_index == 1:
            raise RuntimeError('the arm caught fire')
        return real(config, seed_index, progress)

    # The pool forks, so its processes run the patched function.
    monkeypatch.setattr(katana, 'run_seed', fail_second_seed)
    out = str(tmp_path / 'out')
    with pytest.raises(sweep.SweepError) as err:
        sweep.run_sweep(tiny_sweep(grid=()), out, workers=1, progress=False, figures=False)
    assert 'the arm caught fire' in str(err.value) and '1 finished runs are kept' in str(err.value)
    assert len(run_files(out)) == 1
    monkeypatch.setattr(katana, 'run_seed', real)
    rest = sweep.run_sweep(tiny_sweep(grid=()), out, progress=False, figures=False)
    assert rest['runs_here'] == 1


@pytest.mark.parametrize('other, words', [
    (lambda: tiny_sweep(grid=(('dsm.vigilance', ('0.005', '0.05')),)), 'grid'),
    (lambda: sweep.Sweep('katana', (('dsm.vigilance', ('0.005', '0.02')),), 2,
                         TINY + (('dsm.lms_rate', '0.3'),)), 'dsm.lms_rate'),
    (lambda: tiny_sweep(zipped=True), 'zip'),
])
def test_a_directory_of_another_sweep_is_refused_naming_it(tmp_path, other, words):
    out = str(tmp_path / 'out')
    sweep.run_sweep(tiny_sweep(seeds=1), out, progress=False, figures=False)
    before = run_files(out)
    with pytest.raises(sweep.SweepError) as err:
        sweep.run_sweep(other(), out, progress=False, figures=False)
    assert out in str(err.value) and words in str(err.value)
    assert run_files(out) == before


def test_a_profile_is_applied_recorded_and_a_directory_of_another_profile_refused(
        tmp_path, capsys):
    profile = tmp_path / 'mine.yaml'
    profile.write_text(PROFILE)
    out = str(tmp_path / 'out')
    code = cli.main(['sweep', 'katana', '--grid', 'dsm.vigilance=0.005,0.02', '--seeds', '1',
                     '--out', out, '--profile', str(profile), '--quiet', '--workers', '1']
                    + [f'--set={k}={v}' for k, v in TINY])
    assert code == 0
    capsys.readouterr()
    with open(os.path.join(out, 'summary.json'), encoding='utf-8') as stream:
        written = json.load(stream)
    assert written['profile'] == str(profile)
    assert written['config']['dsm']['select'] == 'exhaustive'
    assert written['config']['as']['vigilance'] == 0.97
    with open(os.path.join(out, 'runs', run_files(out)[0]), encoding='utf-8') as stream:
        assert json.load(stream)['profile'] == str(profile)
    code = cli.main(['sweep', 'katana', '--grid', 'dsm.vigilance=0.005,0.02', '--seeds', '1',
                     '--out', out, '--quiet'] + [f'--set={k}={v}' for k, v in TINY])
    assert code == 2
    message = capsys.readouterr().err
    assert out in message and 'profile' in message and 'paper' in message


def test_a_corrupt_or_foreign_run_file_is_refused_naming_it(tmp_path):
    out = str(tmp_path / 'out')
    sweep.run_sweep(tiny_sweep(seeds=1), out, progress=False, figures=False)
    first, second = (os.path.join(out, 'runs', f) for f in run_files(out))
    with open(first, 'w', encoding='utf-8') as stream:
        stream.write('{"format": 1, "record": ')
    with pytest.raises(sweep.SweepError) as err:
        sweep.run_sweep(tiny_sweep(seeds=1), out, progress=False, figures=False)
    assert first in str(err.value)
    os.unlink(first)
    with open(second, encoding='utf-8') as stream:
        data = json.load(stream)
    data['seed_index'] = 7
    with open(second, 'w', encoding='utf-8') as stream:
        json.dump(data, stream)
    with pytest.raises(sweep.SweepError) as err:
        sweep.run_sweep(tiny_sweep(seeds=1), out, progress=False, figures=False)
    assert second in str(err.value)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / 'run.json'
    write_atomically(path, lambda stream: stream.write(b'old'))

    def half_then_crash(stream):
        stream.write(b'half')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, half_then_crash)
    assert path.read_bytes() == b'old' and os.listdir(tmp_path) == ['run.json']


# -- progress ------------------------------------------------------------------------


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_plain_lines_off_a_terminal_and_a_bar_on_one(tmp_path):
    lines = io.StringIO()
    sweep.run_sweep(tiny_sweep(), str(tmp_path / 'a'), workers=1, stream=lines, figures=False)
    text = lines.getvalue()
    assert '4 runs (2 grid point(s) x 2 seed(s)), 0 already' in text
    assert 'sweep: 4/4 runs done' in text and 'left' in text and '\r' not in text
    terminal = Terminal()
    sweep.run_sweep(tiny_sweep(seeds=3), str(tmp_path / 'a'), workers=1, stream=terminal,
                    figures=False)
    text = terminal.getvalue()
    assert '\r' in text and '6/6' in text and 'sweep: ' in text
    assert 'runs done' not in text
