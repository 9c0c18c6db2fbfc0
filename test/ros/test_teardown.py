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
A node's way out: the executor goes before the node, and a way out that hangs ends.

``run`` is driven here by a recording backend (the order is ``run``'s, whatever the
middleware); the order's reason, a deadlock of rclpy's EventsExecutor with Fast DDS
when the last node is finalised inside the executor's shutdown, is in
``backend_rclpy.release_executor``. The real backends are checked to offer the step.
"""

import subprocess
import sys
import textwrap
import types

from katana_sm.ros import interface
import pytest

pytestmark = pytest.mark.timeout(60)

RECORDING_BACKEND = """
import types
calls = []

class Shutdown(Exception):
    pass

backend = types.SimpleNamespace(
    NAME='recording', ExternalShutdownException=Shutdown,
    init=lambda args=None: calls.append('init'),
    spin=lambda impl=None: calls.append('spin'),
    release_executor=lambda: calls.append('release_executor'),
    try_shutdown=lambda: calls.append('try_shutdown'))


class Node:
    started = False
    impl = None

    def check_parameters(self):
        calls.append('check_parameters')

    def destroy_node(self):
        calls.append('destroy_node')
"""


def recording():
    namespace = {}
    exec(RECORDING_BACKEND, namespace)
    return namespace


def test_run_releases_the_executor_before_it_destroys_the_node(monkeypatch):
    rec = recording()
    monkeypatch.setattr(interface, 'select_backend', lambda name=None: rec['backend'])
    interface.run(rec['Node'])
    assert rec['calls'] == ['init', 'check_parameters', 'spin', 'release_executor',
                            'destroy_node', 'try_shutdown']


def test_the_order_holds_when_the_node_fails_at_start(monkeypatch):
    rec = recording()
    monkeypatch.setattr(interface, 'select_backend', lambda name=None: rec['backend'])

    class Failing(rec['Node']):
        def check_parameters(self):
            raise interface.ConfigError('dsm.vigilence', 'unknown parameter')

    with pytest.raises(SystemExit, match='dsm.vigilence'):
        interface.run(Failing)
    assert rec['calls'] == ['init', 'release_executor', 'destroy_node', 'try_shutdown']


@pytest.mark.parametrize('name', ['rclpy', 'dds'])
def test_both_backends_offer_the_step(name):
    module = pytest.importorskip(interface._BACKENDS[name])
    assert isinstance(module.release_executor, types.FunctionType)


def test_a_way_out_that_hangs_ends_with_every_stack_and_status_1():
    code = RECORDING_BACKEND + textwrap.dedent("""
        import time
        from katana_sm.ros import interface

        class Stuck(Node):
            def destroy_node(self):
                time.sleep(60)  # a teardown that never comes back

        interface.TEARDOWN_DEADLINE_S = 1.0
        interface.select_backend = lambda name=None: backend
        interface.run(Stuck)
        print('returned')
    """)
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 1, result
    assert 'returned' not in result.stdout
    assert 'Timeout (0:00:01)!' in result.stderr, result.stderr
    assert 'in destroy_node' in result.stderr, result.stderr
