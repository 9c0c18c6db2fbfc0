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
The ROS 2 launch files name executables, files and topics that exist.

``launch`` and ``launch_ros`` are not installable here, so the files run against
small stand-ins (``test/fake_launch``) that record what they declare.
"""

import importlib.util
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FAKE = os.path.join(ROOT, 'test', 'fake_launch')


def console_script_names():
    from test_package import console_scripts
    return {entry.split('=')[0].strip() for entry in console_scripts()}


@pytest.fixture
def load_launch(monkeypatch):
    monkeypatch.syspath_prepend(FAKE)
    for name in [m for m in sys.modules if m.split('.')[0] in (
            'launch', 'launch_ros', 'ament_index_python')]:
        monkeypatch.delitem(sys.modules, name)

    def load(name):
        path = os.path.join(ROOT, 'launch', name)
        spec = importlib.util.spec_from_file_location(name.replace('.', '_'), path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.generate_launch_description()
    return load


def nodes_of(description):
    from launch_ros.actions import Node
    return [e for e in description.entities if isinstance(e, Node)]


def test_the_paper_launch_starts_the_paper_graph(load_launch):
    description = load_launch('paper.launch.py')
    nodes = nodes_of(description)
    scripts = console_script_names()
    assert all(n.package == 'katana_sm' and n.executable in scripts for n in nodes)
    by_ns = {(n.namespace, n.executable) for n in nodes}
    for ns, controller in (('as', 'as_controller'), ('dsm', 'dsm_controller'),
                           ('rl', 'rl_controller')):
        assert (ns, 'arm_sim') in by_ns and (ns, controller) in by_ns
    assert {'babbling', 'reaching_task', 'metrics_recorder'} <= {n.executable for n in nodes}
    for node in nodes:
        assert os.path.isfile(node.parameters[0])
        if node.executable.endswith('_controller'):
            assert ('babble_commands', '/babble_commands') in node.remappings


def test_the_hardware_launch_remaps_a_controller_onto_a_ros2_control_stack(load_launch):
    description = load_launch('hardware.launch.py')
    (node,) = nodes_of(description)
    defaults = {a.name: a.default_value for a in description.entities
                if hasattr(a, 'default_value')}
    executable = ''.join(defaults[p.variable_name] if hasattr(p, 'variable_name') else p
                         for p in node.executable)
    assert executable in console_script_names()
    assert defaults['interface'] == 'trajectory'
    remapped = dict(node.remappings)
    assert 'joint_trajectory_controller/joint_trajectory' in remapped
    assert 'joint_states' in remapped
    params = node.parameters[0]
    assert params['mode'] == 'realtime'
