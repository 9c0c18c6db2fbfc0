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
The ROS 2 launch files start what ``katana-sm launch`` starts, from the same description.

``launch`` and ``launch_ros`` are not installable here, so the files run against
stand-ins (``test/fake_launch``) that take the keywords of Jazzy's own classes and
visit the description as launch does (declared arguments, then the opaque function
that builds the nodes once their values are known).
"""

import importlib.util
import os
import sys

from katana_sm import graphs
from katana_sm.core.config import ConfigError
from katana_sm.core.katana import JOINT_NAMES
from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS
from katana_sm.core.protocol import duration_s, schedule
from katana_sm.core.strategies import STRATEGIES
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FAKE = os.path.join(ROOT, 'test', 'fake_launch')


def console_script_names():
    from test_package import console_scripts
    return {entry.split('=')[0].strip() for entry in console_scripts()}


@pytest.fixture
def launch(monkeypatch):
    """Return ``launch(file, **arguments)``: the declared arguments and the nodes started."""
    monkeypatch.syspath_prepend(FAKE)
    for name in [m for m in sys.modules if m.split('.')[0] in (
            'launch', 'launch_ros', 'ament_index_python')]:
        monkeypatch.delitem(sys.modules, name)

    def run(name, **arguments):
        from launch import LaunchContext
        from launch_ros.actions import Node

        path = os.path.join(ROOT, 'launch', name)
        spec = importlib.util.spec_from_file_location(name.replace('.', '_'), path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        description = module.generate_launch_description()
        context = LaunchContext()
        context.launch_configurations.update(arguments)
        declared, nodes, todo = [], [], list(description.entities)
        while todo:
            entity = todo.pop(0)
            if hasattr(entity, 'default_value'):
                declared.append(entity)
            if isinstance(entity, Node):
                nodes.append(entity)
            todo[:0] = entity.execute(context) or []
        return declared, nodes
    return run


def as_started(spec):
    """Return what a launch_ros Node must hold to start ``spec`` as the launcher does."""
    parameters = [str(p) for p in spec.params_files]
    if spec.parameters:
        parameters.append(dict(spec.parameters))
    return {'package': 'katana_sm', 'executable': spec.executable, 'name': spec.name,
            'namespace': spec.namespace, 'parameters': parameters,
            'remappings': [tuple(r) for r in spec.remaps]}


def started(node):
    return {'package': node.package, 'executable': node.executable, 'name': node.name,
            'namespace': node.namespace, 'parameters': node.parameters,
            'remappings': [tuple(r) for r in node.remappings]}


@pytest.mark.parametrize('name', sorted(graphs.GRAPHS))
def test_each_launch_file_starts_the_nodes_katana_sm_launch_starts(launch, name):
    declared, nodes = launch(f'{name}.launch.py')
    specs = graphs.graph(name)
    assert [started(n) for n in nodes] == [as_started(s) for s in specs]
    assert {n.executable for n in nodes} <= console_script_names()
    for node in nodes:
        assert node.output == 'screen'
        assert all(os.path.isfile(p) for p in node.parameters if isinstance(p, str))


@pytest.mark.parametrize('name', sorted(graphs.GRAPHS))
def test_each_launch_file_declares_its_graphs_arguments_with_their_defaults(launch, name):
    declared, _ = launch(f'{name}.launch.py')
    described = graphs.GRAPHS[name].arguments
    assert [(a.name, a.default_value) for a in declared] == [(a.name, a.default)
                                                             for a in described]
    assert [a.choices for a in declared] == [list(a.choices) or None for a in described]


@pytest.mark.parametrize('name', sorted(graphs.GRAPHS))
def test_each_graphs_reaching_task_waits_for_its_recorder_and_a_bags_too(name):
    from katana_sm.ros.bag import _waiting_also_for, NODE_NAME
    specs = graphs.graph(name)
    recorder = [s for s in specs if s.executable == 'metrics_recorder']
    task, = [s for s in specs if s.executable == 'reaching_task']
    assert len(recorder) == 1 and recorder[0].name is None  # the node name waited for
    assert dict(task.parameters)['wait_for_nodes'] == ['metrics_recorder']
    recorded = _waiting_also_for(task, NODE_NAME)
    assert [v for k, v in recorded.parameters if k == 'wait_for_nodes'] == [
        ['metrics_recorder', NODE_NAME]]
    # A recorder started by hand, through the launch argument.
    task, = [s for s in graphs.graph(name, arguments={'wait_for_nodes': ' rosbag2_recorder, b'})
             if s.executable == 'reaching_task']
    assert dict(task.parameters)['wait_for_nodes'] == ['metrics_recorder', 'rosbag2_recorder',
                                                       'b']


def test_the_paper_launch_has_one_arm_per_strategy_each_controller_on_the_babbling(launch):
    _, nodes = launch('paper.launch.py')
    by_ns = {(n.namespace, n.executable) for n in nodes}
    for strategy in STRATEGIES:
        assert (strategy.namespace, 'arm_sim') in by_ns
        assert (strategy.namespace, strategy.executable) in by_ns
    assert {'babbling', 'reaching_task', 'metrics_recorder'} <= {n.executable for n in nodes}
    for node in nodes:
        if node.executable.endswith('_controller'):
            assert ('babble_commands', '/babble_commands') in node.remappings


def test_a_params_file_argument_reaches_every_node_of_the_paper_graph_both_ways(
        launch, tmp_path):
    extra = str(tmp_path / 'extra.yaml')
    _, nodes = launch('paper.launch.py', params_file=extra)
    assert all([p for p in n.parameters if isinstance(p, str)][-1] == extra for n in nodes)
    specs = graphs.graph('paper', arguments={'params_file': extra})
    assert [started(n) for n in nodes] == [as_started(s) for s in specs]
    assert graphs.graph('paper', params_files=(extra,)) == specs


@pytest.mark.parametrize('name', ['paper', 'demo', 'vision'])
def test_mode_realtime_puts_every_arm_controller_babbling_and_task_on_a_timer_both_ways(
        launch, name):
    timed = {'arm_sim': 'rate_hz', 'babbling': 'rate_hz', 'reaching_task': 'rate_hz',
             **{s.executable: 'controller.rate_hz' for s in STRATEGIES}}
    specs = graphs.graph(name, arguments={'mode': 'realtime', 'rate_hz': '50'})
    lockstep = graphs.graph(name)
    assert len(specs) == len(lockstep)
    for spec, before in zip(specs, lockstep):
        given = dict(spec.parameters)
        if spec.executable in timed:
            # The last word, after every params file: no file can leave one in lock-step.
            assert given['mode'] == 'realtime' and given[timed[spec.executable]] == 50.0
        else:
            assert 'mode' not in given, spec  # the recorder, the trackers
        if name == 'vision' and spec.executable == 'arm_sim':
            assert given['camera_rate_hz'] == 50.0  # pybullet films at most once a period
    assert sorted(s.executable for s in specs if s.executable in timed) == sorted(
        ['arm_sim'] * len(STRATEGIES) + [s.executable for s in STRATEGIES]
        + ['babbling', 'reaching_task'])
    _, nodes = launch(f'{name}.launch.py', mode='realtime', rate_hz='50')
    assert [started(n) for n in nodes] == [as_started(s) for s in specs]
    # Lock-step (the default) adds nothing: the files' timing, as before the argument.
    assert all('mode' not in dict(s.parameters) for s in lockstep)
    assert {dict(s.parameters).get('rate_hz') for s in graphs.graph(
        name, arguments={'mode': 'realtime'}) if s.executable == 'babbling'} == {100.0}


def test_a_rate_without_real_time_or_a_bad_rate_is_refused_naming_rate_hz():
    with pytest.raises(ConfigError, match="'rate_hz'.*mode:=realtime"):
        graphs.graph('paper', arguments={'rate_hz': '50'})
    for bad in ('fast', '0', '-5'):
        with pytest.raises(ConfigError, match="'rate_hz'"):
            graphs.graph('paper', arguments={'mode': 'realtime', 'rate_hz': bad})
    with pytest.raises(ConfigError, match="'mode'.*lockstep, realtime"):
        graphs.graph('demo', arguments={'mode': 'real time'})


def by_executable(nodes):
    return {n.executable: n for n in nodes}


def test_the_hardware_launch_drives_the_katana_stack_with_no_argument(launch):
    _, nodes = launch('hardware.launch.py')
    named = by_executable(nodes)
    assert sorted(named) == ['babbling', 'dsm_controller', 'metrics_recorder',
                             'reaching_task']
    node = named['dsm_controller']
    assert node.namespace == '/dsm'
    remapped = dict(node.remappings)
    assert remapped['joint_trajectory_controller/joint_trajectory'] == \
        '/arm_controller/joint_trajectory'
    assert remapped['joint_states'] == '/joint_states'
    assert remapped['hand_position'] == '/hand_position'
    *files, params = node.parameters
    assert [os.path.basename(f) for f in files] == ['paper.yaml', 'katana_stack.yaml']
    assert params['mode'] == 'realtime' and params['controller.interface'] == 'trajectory'
    assert params['controller.rate_hz'] == 7.0
    assert params['controller.trajectory_horizon_s'] == pytest.approx(2.0 / 7.0, abs=1e-15)
    assert params['controller.joints'] == list(ARM_CONTROLLER_JOINTS)
    assert params['controller.workspace.enabled'] is True and params['arm.variant'] == 400
    # The other nodes read the stack's joint states and the tracker's hand for /dsm.
    for name in ('babbling', 'reaching_task'):
        assert dict(named[name].remappings) == {'/dsm/joint_states': '/joint_states'}
        assert named[name].parameters[-1]['arms'] == ['/dsm']
        assert named[name].parameters[-1]['rate_hz'] == 7.0
    assert dict(named['metrics_recorder'].remappings) == {
        '/dsm/hand_position': '/hand_position'}
    assert named['reaching_task'].parameters[-1]['targets'] == 'sequence'


def test_the_hardware_launch_takes_a_model_an_interface_a_rate_and_topics(launch):
    arguments = {'model': 'rl', 'interface': 'velocity', 'rate_hz': '50',
                 'velocity_topic': '/arm/forward_velocity_controller/commands',
                 'thread_priority': '40', 'joints': 'model', 'variant': '300',
                 'workspace': 'false', 'targets': 'ball', 'hand_topic': '/arm/hand'}
    _, nodes = launch('hardware.launch.py', **arguments)
    named = by_executable(nodes)
    node = named['rl_controller']
    assert node.namespace == '/rl'
    params = node.parameters[-1]
    assert params['controller.interface'] == 'velocity'
    assert params['controller.rate_hz'] == 50.0 and isinstance(params['controller.rate_hz'],
                                                               float)
    assert params['controller.trajectory_horizon_s'] == pytest.approx(0.04, abs=1e-15)
    assert params['thread_priority'] == 40
    assert params['controller.joints'] == list(JOINT_NAMES)
    assert params['arm.variant'] == 300 and params['controller.workspace.enabled'] is False
    assert dict(node.remappings)['forward_velocity_controller/commands'] == \
        '/arm/forward_velocity_controller/commands'
    assert dict(node.remappings)['hand_position'] == '/arm/hand'
    assert dict(named['metrics_recorder'].remappings) == {'/rl/hand_position': '/arm/hand'}
    assert named['reaching_task'].parameters[-1]['targets'] == 'ball'
    assert named['babbling'].parameters[-1]['rate_hz'] == 50.0
    specs = graphs.graph('hardware', arguments=arguments)
    assert [started(n) for n in nodes] == [as_started(s) for s in specs]


def test_the_hardware_graphs_joints_are_a_set_or_a_list_of_names():
    def joints(text):
        return dict(graphs.graph('hardware', arguments={'joints': text})[0].parameters)[
            'controller.joints']
    assert joints('a, b,c') == ['a', 'b', 'c']
    assert joints('arm_controller') == list(ARM_CONTROLLER_JOINTS)
    for bad in ('', 'a,,b', 'a,b,a'):
        with pytest.raises(ConfigError, match="'joints'"):
            joints(bad)


def test_the_arm_protocol_and_a_params_file_reach_every_node_of_the_hardware_graph(tmp_path):
    extra = str(tmp_path / 'lab.yaml')
    specs = graphs.graph('hardware', arguments={'protocol': 'arm', 'params_file': extra},
                         params_files=('more.yaml',))
    for spec in specs:
        assert [os.path.basename(str(f)) for f in spec.params_files] == [
            'paper.yaml', 'katana_stack.yaml', 'arm_protocol.yaml', 'more.yaml', 'lab.yaml']


def test_the_papers_protocol_takes_10_hours_at_7_hz_and_the_arms_20_minutes():
    paper = graphs.hardware_protocol('paper')
    assert schedule(paper) == {'babbling_steps': 42000, 'evaluations': 44,
                               'reaching_iterations': 44 * 5000, 'periods': 262000}
    assert duration_s(paper, 7.0) / 3600.0 == pytest.approx(10.40, abs=0.005)
    arm = graphs.hardware_protocol('arm')
    # Evaluations at 0, 1050, 2100 (without and with the tool), 3150 and 4200.
    assert schedule(arm) == {'babbling_steps': 4200, 'evaluations': 6,
                             'reaching_iterations': 6 * 700, 'periods': 8400}
    assert duration_s(arm, 7.0) == pytest.approx(1200.0, abs=1e-9)
    assert arm.has_tool and arm.eval.stops == 14 and arm.arm.variant == 400
    with pytest.raises(ConfigError, match="'rate_hz'"):
        duration_s(arm, 0.0)


def test_a_model_that_is_no_strategy_is_refused_by_both_launchers(launch):
    with pytest.raises(RuntimeError, match='model'):
        launch('hardware.launch.py', model='svm')
    with pytest.raises(ConfigError, match="'model'.*svm"):
        graphs.graph('hardware', arguments={'model': 'svm'})


def test_an_unknown_launch_argument_or_a_bad_value_is_refused_naming_it():
    with pytest.raises(ConfigError, match="'modle'.*model, interface"):
        graphs.graph('hardware', arguments={'modle': 'dsm'})
    with pytest.raises(ConfigError, match="'rate_hz'.*float.*fast"):
        graphs.graph('hardware', arguments={'rate_hz': 'fast'})
    with pytest.raises(ConfigError, match="'graph'.*unknown graph 'papre'"):
        graphs.graph('papre')


def test_the_stand_ins_refuse_a_keyword_the_real_classes_do_not_take(launch):
    launch('paper.launch.py')  # puts the stand-ins on the path
    from launch.actions import DeclareLaunchArgument
    from launch_ros.actions import Node

    with pytest.raises(TypeError, match='remapings'):
        Node(package='katana_sm', executable='arm_sim', remapings=[])
    with pytest.raises(TypeError):
        Node(package='katana_sm', executable='arm_sim', cmd=['x'])
    with pytest.raises(TypeError):
        DeclareLaunchArgument('model', default='dsm')
    Node(package='katana_sm', executable='arm_sim', respawn=True, emulate_tty=True,
         sigterm_timeout='10', additional_env={'A': 'b'})
