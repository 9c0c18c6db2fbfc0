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
A node's way out: the executor goes before the node, a way out that hangs ends, and
the processes of a domain destroy their nodes one at a time.

``run`` is driven here with rclpy's steps replaced by recording ones (the order is
``run``'s own); the order's reason, a deadlock of rclpy's EventsExecutor with Fast DDS
when the last node is finalised inside the executor's shutdown, is in
``interface.release_executor``.
"""

import os
import subprocess
import sys
import tempfile
import textwrap
import threading
import time

from katana_sm.ros import interface
import pytest

pytestmark = pytest.mark.timeout(60)

RECORDING_STEPS = """
from katana_sm.ros import interface
calls = []


class Node:
    started = False

    def check_parameters(self):
        calls.append('check_parameters')

    def destroy_node(self):
        calls.append('destroy_node')


def record(name):
    def step(*args, **kwargs):
        calls.append(name)
    return step


def install(setter=lambda name, step: setattr(interface, name, step)):
    for name in ('init', 'spin', 'release_executor', 'try_shutdown'):
        setter(name, record(name))
"""


def recording(monkeypatch):
    namespace = {}
    exec(RECORDING_STEPS, namespace)
    namespace['install'](lambda name, step: monkeypatch.setattr(interface, name, step))
    return namespace


def test_run_releases_the_executor_before_it_destroys_the_node(monkeypatch):
    rec = recording(monkeypatch)
    interface.run(rec['Node'])
    assert rec['calls'] == ['init', 'check_parameters', 'spin', 'release_executor',
                            'destroy_node', 'try_shutdown']


def test_the_order_holds_when_the_node_fails_at_start(monkeypatch):
    rec = recording(monkeypatch)

    class Failing(rec['Node']):
        def check_parameters(self):
            raise interface.ConfigError('dsm.vigilence', 'unknown parameter')

    with pytest.raises(SystemExit, match='dsm.vigilence'):
        interface.run(Failing)
    assert rec['calls'] == ['init', 'release_executor', 'destroy_node', 'try_shutdown']


def test_a_way_out_that_hangs_ends_with_every_stack_and_status_1():
    code = RECORDING_STEPS + textwrap.dedent("""
        import time

        class Stuck(Node):
            def destroy_node(self):
                time.sleep(60)  # a teardown that never comes back

        install()
        interface.TEARDOWN_DEADLINE_S = 1.0
        interface.run(Stuck)
        print('returned')
    """)
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 1, result
    assert 'returned' not in result.stdout
    assert 'Timeout (0:00:01)!' in result.stderr, result.stderr
    assert 'in destroy_node' in result.stderr, result.stderr


def _turns(monkeypatch, tmp_path):
    monkeypatch.setattr(tempfile, 'tempdir', str(tmp_path))
    monkeypatch.setenv('ROS_DOMAIN_ID', '77')
    return interface


def _hold(turns, events, name, release, **turn):
    with turns.one_teardown_at_a_time(settle_s=0.0, **turn):
        events.append(f'{name} in')
        release.wait(10)
        events.append(f'{name} out')


def test_nodes_are_destroyed_one_process_at_a_time(monkeypatch, tmp_path):
    turns = _turns(monkeypatch, tmp_path)
    events, first_done, second_done = [], threading.Event(), threading.Event()
    first = threading.Thread(target=_hold, args=(turns, events, 'A', first_done))
    first.start()
    while events != ['A in']:
        time.sleep(0.001)
    # A second holder (another open file: flock sees another process) waits its turn.
    second = threading.Thread(target=_hold, args=(turns, events, 'B', second_done))
    second.start()
    time.sleep(0.3)
    assert events == ['A in']
    first_done.set()
    second_done.set()
    first.join(10)
    second.join(10)
    assert events == ['A in', 'A out', 'B in', 'B out']
    assert os.path.basename(turns.teardown_lock_path()) == (
        f'katana_sm-{os.getuid()}-domain77-teardown.lock')


def test_a_turn_that_does_not_come_is_not_waited_for_longer(monkeypatch, tmp_path):
    turns = _turns(monkeypatch, tmp_path)
    events, never = [], threading.Event()
    stuck = threading.Thread(target=_hold, args=(turns, events, 'A', never), daemon=True)
    stuck.start()
    while events != ['A in']:
        time.sleep(0.001)
    done = threading.Event()
    done.set()
    _hold(turns, events, 'B', done, turn_s=0.2)
    assert events == ['A in', 'B in', 'B out']
    never.set()
    stuck.join(10)
