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
One node code, two backends: the example node behaves the same on rclpy and on DDS.

rclpy is the real one (ROS 2 Jazzy's wheels, installed by the project's set-up where
PyPI has them); where it cannot be imported the rclpy cases skip, saying so.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from ros_support import child_env, HERE, RCLPY_MISSING

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(180)

EXAMPLE = os.path.join(HERE, 'example_node.py')
BACKENDS = {'rclpy': {'backend': 'rclpy'}, 'dds': {'backend': 'dds'}}
needs_rclpy = pytest.mark.skipif(RCLPY_MISSING is not None, reason=str(RCLPY_MISSING))
#: In a child, before katana_sm: make ``import rclpy`` fail as where it is not installed.
WITHOUT_RCLPY = "import sys; sys.modules['rclpy'] = None; "

PARAMS_YAML = """
/**:
  ros__parameters:
    text: yo
/demo/talk:
  ros__parameters:
    count: 3
    dsm:
      vigilance: 0.2
"""


def run_example(backend, *ros_args, timeout=60):
    result = subprocess.run(
        [sys.executable, EXAMPLE, '--ros-args', '-r', '__ns:=/demo', '-r', '__node:=talk',
         *ros_args], env=child_env(**BACKENDS[backend]), capture_output=True, text=True,
        timeout=timeout)
    return result


@pytest.fixture
def params_file(tmp_path):
    path = tmp_path / 'example.yaml'
    path.write_text(PARAMS_YAML)
    return str(path)


def backend_param(name):
    return pytest.param(name, marks=needs_rclpy) if name == 'rclpy' else name


@needs_rclpy
def test_the_example_node_behaves_the_same_on_rclpy_and_on_dds(params_file):
    reports = {}
    for backend in BACKENDS:
        result = run_example(backend, '--params-file', params_file, '-p', 'rate_hz:=100.0')
        assert result.returncode == 0, result.stderr
        report = json.loads(result.stdout.strip().splitlines()[-1])
        assert report.pop('backend') == backend
        # The warning logged on every tick is throttled to one per hour: printed once.
        assert result.stderr.count('ticking') == 1, result.stderr
        assert '[demo.talk]' in result.stderr
        reports[backend] = report
    assert reports['rclpy'] == reports['dds']
    report = reports['dds']
    assert report['name'] == '/demo/talk'
    assert report['params'] == {'rate_hz': 100.0, 'text': 'yo', 'count': 3,
                                'gains': [1.0, 2.0], 'verbose': False}
    assert report['dsm'] == {'vigilance': 0.2, 'select': 'jointwise'}
    assert report['topic'] == '/demo/chatter'
    assert report['received'] == ['yo 1', 'yo 2', 'yo 3']
    assert report['warnings'] == 1
    assert report['stamp_is_time'] and report['now_s_positive']


@pytest.mark.parametrize('backend', [backend_param(b) for b in sorted(BACKENDS)])
@pytest.mark.parametrize('args,key', [
    (['-p', 'dsm.vigilance:=2.0'], 'dsm.vigilance'),
    (['-p', 'count:=many'], 'count'),
    (['-p', 'gains:=oops'], 'gains'),
    (['-p', 'typo_rate:=3.0'], 'typo_rate'),
])
def test_a_bad_parameter_stops_the_node_at_start_naming_the_key(backend, args, key):
    result = run_example(backend, *args)
    assert result.returncode != 0
    assert f"parameter '{key}'" in result.stderr, result.stderr
    assert result.stdout == ''


def backend_chosen(without_rclpy=False, **env_args):
    code = ((WITHOUT_RCLPY if without_rclpy else '')
            + 'from katana_sm.ros.interface import backend_name; print(backend_name())')
    return subprocess.run([sys.executable, '-c', code], env=child_env(**env_args),
                          capture_output=True, text=True, timeout=60)


@needs_rclpy
def test_the_backend_is_rclpy_when_importable_and_dds_otherwise():
    assert backend_chosen().stdout.strip() == 'rclpy'
    assert backend_chosen(without_rclpy=True).stdout.strip() == 'dds'


@needs_rclpy
def test_the_environment_variable_forces_either_backend():
    assert backend_chosen(backend='dds').stdout.strip() == 'dds'
    assert backend_chosen(backend='rclpy').stdout.strip() == 'rclpy'


def test_forcing_rclpy_where_it_is_missing_fails_with_a_hint():
    result = backend_chosen(without_rclpy=True, backend='rclpy')
    assert result.returncode != 0
    assert "pip install 'katana_sm[ros]'" in result.stderr
    assert 'source /opt/ros/jazzy/setup.bash' in result.stderr


def test_an_unknown_backend_name_is_an_error_naming_the_variable():
    result = backend_chosen(backend='zenoh')
    assert result.returncode != 0
    assert 'KATANA_SM_BACKEND' in result.stderr


@pytest.mark.parametrize('backend', [backend_param(b) for b in sorted(BACKENDS)])
@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_stop_a_spinning_node_cleanly(backend, signum):
    process = subprocess.Popen(
        [sys.executable, EXAMPLE, '--ros-args', '-p', 'count:=1000000', '-p', 'rate_hz:=20.0'],
        env=child_env(**BACKENDS[backend]), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        # The first (throttled) warning means the node is spinning.
        line = process.stderr.readline()
        assert 'ticking' in line, line
        process.send_signal(signum)
        _, err = process.communicate(timeout=30)
    finally:
        process.kill()
        process.wait()
    assert process.returncode == 0, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('backend', [backend_param(b) for b in sorted(BACKENDS)])
def test_a_float_written_without_a_dot_is_a_float_on_both_backends_as_in_rcl(backend):
    # YAML 1.1 reads '1e-05' as a string; rcl reads it as a double, and so must we.
    result = run_example(backend, '-p', 'dsm.vigilance:=1e-05', '-p', 'rate_hz:=1E2')
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report['dsm']['vigilance'] == 1e-05
    assert report['params']['rate_hz'] == 100.0


@needs_rclpy
def test_a_real_rclpy_node_lists_the_nodes_of_the_dds_backend():
    # ros_discovery_info, as rmw_cyclonedds publishes it, is where rclpy's graph looks.
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    process = subprocess.Popen(
        [sys.executable, EXAMPLE, '--ros-args', '-r', '__ns:=/demo', '-r', '__node:=talk',
         '-p', 'count:=1000000', '-p', 'rate_hz:=20.0'],
        env=child_env(backend='dds'), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True)
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node('lister', context=context)
        end = time.monotonic() + 30.0
        names = []
        while ('talk', '/demo') not in names and time.monotonic() < end:
            time.sleep(0.1)
            names = node.get_node_names_and_namespaces()
        assert ('talk', '/demo') in names, names
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=30)


LOG_EVERY_LEVEL = """
from katana_sm.ros.interface import Node, init, shutdown
init([])
node = Node('logs')
for _ in range(2):
    for level in ('debug', 'info', 'warning', 'error', 'fatal'):
        getattr(node.logger, level)(f'a {level} line')
node.destroy_node()
shutdown()
print('done')
"""


@pytest.mark.parametrize('backend', [backend_param('rclpy'), 'dds'])
def test_a_node_logs_at_every_severity_from_one_call_site(backend):
    # rclpy refuses two severities from one line of code: the backend must not funnel
    # every severity through one call (a controller's first error used to raise there).
    result = subprocess.run([sys.executable, '-c', LOG_EVERY_LEVEL],
                            env=child_env(**BACKENDS[backend]), capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == 'done'
    for level in ('info', 'warning', 'error', 'fatal'):
        assert f'a {level} line' in result.stderr, result.stderr
