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

"""The launcher stops its whole graph on SIGTERM, Ctrl-C, or its own death: no orphans."""

import os
import re
import signal
import subprocess
import sys
import time

from katana_sm.ros.launcher import Launcher, NodeSpec
import pytest
from ros_support import child_env

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(180)

GRAPH = """
import sys
from katana_sm.ros.launcher import NodeSpec, run_graph
specs = [NodeSpec('example_node', name='a', namespace='/as', parameters={'count': 10**9}),
         NodeSpec('example_node', name='b', namespace='/dsm', parameters={'count': 10**9})]
if 'stubborn' in sys.argv:
    specs.append(NodeSpec('stubborn_node'))
for how in ('segv', 'exit'):
    if how in sys.argv:
        specs.append(NodeSpec('crashing_node', parameters={'how': how}))
sys.exit(run_graph(specs, until=None, grace_s=1.0))
"""


def running(pid):
    """Return whether ``pid`` exists now and is not a zombie."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            return stat.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except FileNotFoundError:
        return False


def gone(pid, wait_s=10.0):
    """Return whether ``pid`` is gone (zombies count as alive), waiting up to ``wait_s``."""
    end = time.monotonic() + wait_s
    while running(pid):
        if time.monotonic() >= end:
            return False
        time.sleep(0.05)
    return True


def start_graph(*flags):
    """Start the launcher; return it and the pids of its nodes and grandchildren."""
    launcher = subprocess.Popen([sys.executable, '-c', GRAPH, *flags], env=child_env(),
                                stderr=subprocess.PIPE, text=True)
    expected_nodes = 2 + sum(f in flags for f in ('stubborn', 'segv', 'exit'))
    node_pids, grandchild_pids, spinning = [], [], 0
    lines = []
    while len(node_pids) < expected_nodes or spinning < 2 or (
            'stubborn' in flags and not grandchild_pids):
        line = launcher.stderr.readline()
        assert line, 'launcher ended early:\n' + ''.join(lines)
        lines.append(line)
        node_pids += [int(p) for p in re.findall(r'started .* \(pid (\d+)\)', line)]
        grandchild_pids += [int(p) for p in re.findall(r'grandchild pid (\d+)', line)]
        spinning += line.count('ticking')
    launcher.early_lines = lines
    return launcher, node_pids, grandchild_pids


@pytest.mark.rclpy
def test_sigterm_to_the_launcher_stops_every_node_and_leaves_no_orphans():
    launcher, nodes, _ = start_graph()
    launcher.send_signal(signal.SIGTERM)
    _, err = launcher.communicate(timeout=60)
    assert launcher.returncode == 0, err
    assert all(gone(pid) for pid in nodes)
    # SIGINT was enough: the nodes shut down cleanly, nothing needed SIGKILL.
    assert 'SIGKILL' not in err and 'exited with 0' in err


@pytest.mark.rclpy
def test_ctrl_c_to_the_launcher_stops_every_node():
    launcher, nodes, _ = start_graph()
    launcher.send_signal(signal.SIGINT)
    launcher.communicate(timeout=60)
    assert all(gone(pid) for pid in nodes)


@pytest.mark.rclpy
def test_a_node_that_ignores_signals_is_killed_with_its_children_after_the_grace_period():
    launcher, nodes, grandchildren = start_graph('stubborn')
    launcher.send_signal(signal.SIGTERM)
    _, err = launcher.communicate(timeout=60)
    assert 'SIGTERM' in err and 'SIGKILL' in err, err
    assert all(gone(pid) for pid in nodes + grandchildren)
    # It did not stop when asked: the launch failed, and says which node.
    assert launcher.returncode == 128 + signal.SIGKILL, err
    assert re.search(r'failed: stubborn_node was killed with SIGKILL', err), err


def wait_for_line(launcher, pattern):
    """Read the launcher's stderr until a line matches ``pattern``; return all it wrote."""
    lines = list(launcher.early_lines)
    while not any(re.search(pattern, line) for line in lines):
        line = launcher.stderr.readline()
        assert line, 'launcher ended early:\n' + ''.join(lines)
        lines.append(line)
    return ''.join(lines)


@pytest.mark.rclpy
@pytest.mark.parametrize('how, code, why', [
    ('segv', 128 + signal.SIGSEGV, 'died by SIGSEGV'),
    ('exit', 3, 'exited with status 3')])
def test_a_node_that_crashes_or_fails_makes_the_launch_fail_naming_it(how, code, why):
    launcher, _, _ = start_graph(how)
    seen = wait_for_line(launcher, r'crashing_node exited with')
    launcher.send_signal(signal.SIGTERM)
    _, err = launcher.communicate(timeout=60)
    err = seen + err
    assert launcher.returncode == code, err
    assert f'failed: crashing_node {why}' in err, err
    # The nodes that stopped when asked are not blamed.
    assert 'as/a ' not in err.split('failed:')[1], err


@pytest.mark.rclpy
def test_a_node_killed_from_outside_makes_the_launch_fail_naming_it():
    launcher, nodes, _ = start_graph()
    os.kill(nodes[1], signal.SIGKILL)   # as the OOM killer would
    wait_for_line(launcher, r'dsm/b exited with -9')
    launcher.send_signal(signal.SIGTERM)
    _, err = launcher.communicate(timeout=60)
    assert launcher.returncode == 128 + signal.SIGKILL, err
    assert 'failed: dsm/b died by SIGKILL' in err, err


@pytest.mark.rclpy
def test_nodes_die_with_a_killed_launcher():
    launcher, nodes, _ = start_graph()
    launcher.kill()
    launcher.wait(timeout=30)
    assert all(gone(pid) for pid in nodes)


@pytest.mark.rclpy
def test_leaving_the_with_block_reaps_the_whole_graph(tmp_path):
    specs = [NodeSpec('example_node', name='c', parameters={'count': 10**9})]
    env = {'PYTHONPATH': child_env()['PYTHONPATH']}
    with open(tmp_path / 'launcher.log', 'w') as log:
        with Launcher(specs, env=env, grace_s=1.0, log=log) as graph:
            pids = graph.pids()
            assert all(running(pid) for pid in pids)
    assert all(p.returncode is not None for _, p in graph.processes)
    assert all(gone(pid) for pid in pids)


@pytest.mark.rclpy
def test_run_graph_reports_a_crashed_node_even_when_the_watched_node_ended_well(tmp_path):
    from katana_sm.ros.launcher import run_graph

    specs = [NodeSpec('crashing_node', parameters={'how': 'segv'}),
             NodeSpec('example_node', name='w', parameters={'count': 150})]
    env = {'PYTHONPATH': child_env()['PYTHONPATH']}
    with open(tmp_path / 'launcher.log', 'w') as log:
        code = run_graph(specs, env=env, until='example_node', timeout_s=120, log=log)
    text = (tmp_path / 'launcher.log').read_text()
    assert 'w exited with 0' in text, text
    # Each exit is logged once: as it happens, or at the shutdown, not both.
    assert text.count('crashing_node exited with') == 1, text
    assert text.count('w exited with') == 1, text
    assert code == 128 + signal.SIGSEGV and 'failed: crashing_node died by SIGSEGV' in text


def test_the_liveness_check_tells_a_live_process_from_a_dead_one():
    child = subprocess.Popen(['sleep', '30'])
    assert running(child.pid) and not gone(child.pid, wait_s=0.0)
    child.kill()
    child.wait()
    assert not running(child.pid) and gone(child.pid, wait_s=0.0)


def test_node_specs_become_ros_args():
    spec = NodeSpec('katana_sm.nodes.controller:dsm_controller', name='ctrl', namespace='/dsm',
                    params_files=('config/dsm.yaml',), remaps=(('commands', '/arm/cmd'),),
                    parameters={'seed': 3, 'verbose': True, 'joints': ['a', 'b']})
    assert spec.ros_args() == [
        '--ros-args', '-r', '__ns:=/dsm', '-r', '__node:=ctrl',
        '--params-file', 'config/dsm.yaml', '-r', 'commands:=/arm/cmd',
        '-p', 'seed:=3', '-p', 'verbose:=true', '-p', 'joints:=[a, b]']
    assert spec.command()[1:4] == ['-m', 'katana_sm.ros.launcher',
                                   'katana_sm.nodes.controller:dsm_controller']
    assert spec.label == 'dsm/ctrl'
    assert spec.executable == 'dsm_controller'
    assert NodeSpec('katana_sm.nodes.arm_sim').executable == 'arm_sim'


def test_children_get_the_domain_and_the_loopback_configuration(monkeypatch):
    from katana_sm.ros import dds_config
    monkeypatch.delenv(dds_config.RANGE_ENV, raising=False)
    monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', '/somewhere/else.xml')
    monkeypatch.setenv('CYCLONEDDS_URI', 'file:///lan.xml')
    env = Launcher([], env={'ROS_DOMAIN_ID': '7'}).env
    assert env['ROS_DOMAIN_ID'] == '7'
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == dds_config.FASTDDS_PROFILE
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'CYCLONEDDS_URI' not in env


def test_a_string_parameter_rcl_would_read_as_another_value_is_quoted():
    # rcl reads -p values as YAML: an empty checkpoint would be no value at all.
    spec = NodeSpec('katana_sm.nodes.controller:dsm_controller',
                    parameters={'checkpoint': '', 'mode': 'realtime', 'tag': '0.5',
                                'rate_hz': 7.0})
    assert spec.ros_args()[1:] == ['-p', "checkpoint:=''", '-p', 'mode:=realtime',
                                   '-p', "tag:='0.5'", '-p', 'rate_hz:=7.0']
