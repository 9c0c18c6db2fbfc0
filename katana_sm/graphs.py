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
The node graphs: one description of each, from which both ways of starting it build.

``katana-sm launch NAME [arg:=value ...]`` starts the description's
:class:`~katana_sm.ros.launcher.NodeSpec` list as processes (:func:`graph`);
``ros2 launch katana_sm NAME.launch.py [arg:=value ...]`` on a ROS 2 machine turns
the same list into ``launch_ros.actions.Node`` actions (:func:`launch_description`,
which the files in ``launch/`` call). Both take the graph's launch arguments
(:attr:`Graph.arguments`), so the same nodes, namespaces, parameter files and
remappings start either way.

- ``paper``: the paper's set-up, one arm per strategy
  (:data:`katana_sm.core.strategies.STRATEGIES`: ``/as``, ``/dsm``, ``/rl``), each a
  simulated arm and its controller, one ``babbling``, one ``reaching_task`` and one
  ``metrics_recorder``, in lock-step (``mode:=realtime [rate_hz:=R]``: every arm,
  controller, the babbling and the task on timers instead). Each controller's markers
  stand at its arm's place in a row (``view.offset``,
  :func:`katana_sm.core.view.arm_offsets`, ``view_spacing:=`` metres apart).
- ``demo``: the same graph with ``config/demo.yaml``'s shortened protocol on top.
- ``vision``: the paper's graph with pybullet arms, a camera and a tracker per arm,
  whose camera topics are moved into its namespace (``/dsm/camera/image_raw`` ...);
  the simulator's true hand goes to ``<arm>/true_hand_position``, which only the
  recorder reads, so errors are true distances also when the camera cannot see the
  hand.
- ``hardware``: the paper's experiment on one real arm, in real time: one controller
  (``model:=dsm``, a strategy's group), the babbling, the reaching task and the
  recorder, remapped onto the arm's ros2_control stack (by default the Katana 400
  6M180's: ``/joint_states``, ``/arm_controller/joint_trajectory`` at 7 Hz over five
  joints) and its camera tracker (``/hand_position``).
"""

import dataclasses
import os
import typing

from katana_sm.core.config import check_range, ConfigError
from katana_sm.core.katana import JOINT_NAMES
from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS
from katana_sm.core.strategies import by_group, STRATEGIES
from katana_sm.core.view import arm_offsets, ARM_SPACING_M
from katana_sm.ros.launcher import NodeSpec

#: The package whose executables the launch files start.
PACKAGE = 'katana_sm'


def config_dir():
    """Return the directory of the parameter files (installed share or source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return os.path.join(get_package_share_directory(PACKAGE), 'config')
    except (ImportError, LookupError, ValueError, OSError):
        # OSError: ament_index_python installed (the rclpy wheels bring it) but no
        # workspace sourced, so AMENT_PREFIX_PATH is unset.
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        return os.path.join(here, 'config')


def config_file(name):
    """Return the path of ``config/<name>.yaml``, checking it exists."""
    path = os.path.join(config_dir(), name + '.yaml')
    if not os.path.isfile(path):
        raise FileNotFoundError(f'no parameter file {path}')
    return path


def controller_module(strategy):
    """Return the launcher's module of ``strategy``'s controller (its console script)."""
    return 'katana_sm.nodes.controller:' + strategy.executable


@dataclasses.dataclass(frozen=True)
class LaunchArgument:
    """
    A launch argument of a graph (``name:=value`` to either launcher).

    :param name: its name.
    :param default: its default, as text (a launch argument is text).
    :param description: what it sets.
    :param choices: the values it may take (empty: any).
    :param kind: what the text is read as: ``str``, ``float``, ``int`` or ``bool``.
    """

    name: str
    default: str
    description: str = ''
    choices: typing.Tuple[str, ...] = ()
    kind: type = str

    def value(self, text):
        """
        Return ``text`` read as this argument's kind.

        :raises ConfigError: naming the argument, for a value it cannot take.
        """
        text = str(text)
        if self.choices and text not in self.choices:
            raise ConfigError(self.name, f"must be one of {', '.join(self.choices)}; "
                                         f'got {text!r}')
        try:
            if self.kind is bool:
                if text.lower() not in ('true', 'false'):
                    raise ValueError(text)
                return text.lower() == 'true'
            return self.kind(text)
        except ValueError:
            raise ConfigError(self.name, f'expected {self.kind.__name__}, got {text!r}') from None


@dataclasses.dataclass(frozen=True)
class Graph:
    """
    The description of one graph.

    :param name: its name (``katana-sm launch NAME``, ``launch/NAME.launch.py``).
    :param summary: one line on what it is.
    :param arguments: its :class:`LaunchArgument` tuple.
    :param nodes: ``nodes(values, params_files, csv_path, seed)`` returns its
        :class:`~katana_sm.ros.launcher.NodeSpec` list; ``values`` holds every
        argument's value, read as its kind.
    """

    name: str
    summary: str
    arguments: typing.Tuple[LaunchArgument, ...]
    nodes: typing.Callable

    def values(self, given=None):
        """
        Return every argument's value: ``given`` (``{name: text}``) over the defaults.

        :raises ConfigError: naming an unknown argument or a bad value.
        """
        given = dict(given or {})
        known = {a.name: a for a in self.arguments}
        for name in given:
            if name not in known:
                raise ConfigError(name, f'not a launch argument of the {self.name} graph '
                                        f"(it has: {', '.join(known) or 'none'})")
        return {name: a.value(given.get(name, a.default)) for name, a in known.items()}


#: The lock-step graphs' extra parameter file (``<arg>:=`` of their launch files).
PARAMS_FILE = LaunchArgument('params_file', '',
                             "a parameter file applied after the graph's own ('': none)")


#: The lock-step graphs' distance between the arms in the viewers (``view.offset``).
VIEW_SPACING = LaunchArgument('view_spacing', repr(ARM_SPACING_M),
                              'distance between neighbouring arms in RViz2 and Foxglove (m)',
                              kind=float)


#: Every graph's node that its reaching task's start waits for: started with the others,
#: the recorder may discover the arms only after the first evaluation began (on a loaded
#: machine, 5 of the first 8 stops of a lock-step run were lost so).
RECORDER_NODE = 'metrics_recorder'

#: More nodes to wait for (``wait_for_nodes:=a,b``): a bag recorder started by hand.
WAIT_FOR = LaunchArgument('wait_for_nodes', '',
                          "more nodes the reaching task's start waits for, comma-separated: "
                          "a recorder started by hand (ros2 bag record's rosbag2_recorder, "
                          "katana-sm record's katana_sm_recorder)")


#: The lock-step graphs' timing (``mode:=``, ``rate_hz:=``): lock-step as their files say,
#: or every node in real time on its own timer. Given as each node's last word (``-p``), so
#: no controller can be left in lock-step by a params file that names them one by one.
MODE = LaunchArgument('mode', 'lockstep', 'lockstep (every arm one 10 ms period per '
                      "command, as fast as messages go round: the harness's numbers) or "
                      'realtime (every node on its own timer at rate_hz)',
                      ('lockstep', 'realtime'))
#: The real-time rate when ``rate_hz:=`` is not given: the paper's 10 ms period.
REALTIME_HZ = 100.0
RATE = LaunchArgument('rate_hz', '', "with mode:=realtime, every node's rate in Hz "
                      f"('': {REALTIME_HZ:g}, the paper's 10 ms period)")


def realtime_hz(values):
    """
    Return the rate of ``mode:=realtime`` (Hz), or None for lock-step.

    :raises ConfigError: naming ``rate_hz`` for a rate that is no positive number, or one
        given in lock-step, where the arms' period is the protocol's.
    """
    text = values[RATE.name].strip()
    if values[MODE.name] == 'lockstep':
        if text:
            raise ConfigError(RATE.name, 'sets the real-time rate: give it with '
                                         f'mode:=realtime (got rate_hz:={text} in lock-step)')
        return None
    try:
        rate = float(text) if text else REALTIME_HZ
    except ValueError:
        raise ConfigError(RATE.name, f'expected a rate in Hz, got {text!r}') from None
    check_range(RATE.name, rate, 0.0, 10_000.0, low_open=True)  # as the nodes check it
    return rate


def _in_real_time(spec, rate_hz):
    # The parameters that put one node of a lock-step graph on a timer at rate_hz.
    if spec.module in {controller_module(s) for s in STRATEGIES}:
        timing = (('mode', 'realtime'), ('controller.rate_hz', rate_hz))
    elif spec.module in ('katana_sm.nodes.arm_sim', 'katana_sm.nodes.babbling',
                         'katana_sm.nodes.reaching_task'):
        timing = (('mode', 'realtime'), ('rate_hz', rate_hz))
    else:
        return spec  # the recorder and the trackers follow the streams they read
    return dataclasses.replace(spec, parameters=spec.parameters + timing)


def _waited(values):
    # The nodes of the wait_for_nodes argument.
    return tuple(n.strip() for n in values[WAIT_FOR.name].split(',') if n.strip())


def _task_waits_for(more=()):
    # The reaching task's wait_for_nodes parameter: the graph's recorder, then ``more``.
    return (('wait_for_nodes', [RECORDER_NODE, *more]),)


def _seeded(seed):
    return (('seed', seed),) if seed is not None else ()


def paper_graph(params_files=(), csv_path=None, seed=None, view_spacing=ARM_SPACING_M,
                wait_for=(), rate_hz=None):
    """
    Return the node specs of the paper's graph.

    :param params_files: parameter files applied after ``config/paper.yaml``.
    :param csv_path: where the recorder writes its rows (default: its parameter).
    :param seed: seed of babbling, reaching task and the controllers (default: the files').
    :param view_spacing: distance between neighbouring arms in the viewers (m).
    :param wait_for: more nodes the reaching task waits for, besides the recorder.
    :param rate_hz: None: the files' timing (lock-step); a rate: every arm, controller,
        the babbling and the task in real time at it (``mode:=realtime``).
    """
    files = (config_file('paper'),) + tuple(params_files)
    # A controller's node name is its strategy's executable, so the controllers cannot
    # share a section of paper.yaml: what they all take comes first, in a file of its own.
    controller_files = (config_file('controllers'),) + files
    offsets = arm_offsets(len(STRATEGIES), view_spacing)
    specs = []
    for strategy, offset in zip(STRATEGIES, offsets):
        specs.append(NodeSpec('katana_sm.nodes.arm_sim', namespace=strategy.namespace,
                              params_files=files))
        view = (('view.offset', [float(v) for v in offset]),)
        specs.append(NodeSpec(controller_module(strategy), namespace=strategy.namespace,
                              params_files=controller_files,
                              remaps=(('babble_commands', '/babble_commands'),),
                              parameters=_seeded(seed) + view))
    specs.append(NodeSpec('katana_sm.nodes.babbling', params_files=files,
                          parameters=_seeded(seed)))
    specs.append(NodeSpec('katana_sm.nodes.reaching_task', params_files=files,
                          parameters=_seeded(seed) + _task_waits_for(wait_for)))
    # Every hand comes from an arm_sim (transient local): what an arm sent before it found
    # the recorder is not lost (docs/middleware.md, "The first evaluation whole").
    recorder = (('durable_hands', True),) + ((('csv_path', csv_path),) if csv_path else ())
    specs.append(NodeSpec('katana_sm.nodes.metrics_recorder', params_files=files,
                          parameters=recorder))
    if rate_hz is not None:
        specs = [_in_real_time(spec, float(rate_hz)) for spec in specs]
    return specs


#: The camera topics an arm_sim publishes and a tracker reads.
CAMERA_TOPICS = ('/camera/image_raw', '/camera/depth/image_raw', '/camera/camera_info')


def camera_remaps(namespace):
    """Return the remaps that move the camera topics into ``namespace``."""
    return tuple((topic, namespace.rstrip('/') + topic) for topic in CAMERA_TOPICS)


def vision_graph(params_files=(), csv_path=None, seed=None, view_spacing=ARM_SPACING_M,
                 wait_for=(), rate_hz=None):
    """
    Return the node specs of the vision graph.

    :param params_files: parameter files applied after ``paper.yaml`` and ``vision.yaml``.
    :param csv_path: where the recorder writes its rows.
    :param seed: seed of babbling, reaching task and the controllers.
    :param view_spacing: distance between neighbouring arms in the viewers (m).
    :param wait_for: more nodes the reaching task waits for, besides the recorder.
    :param rate_hz: as :func:`paper_graph`'s; in real time each camera films at that rate
        too (a pybullet arm renders at most once a period).
    """
    files = (config_file('vision'),) + tuple(params_files)
    specs = []
    arms = [s.namespace for s in STRATEGIES]
    truth = tuple((ns + '/hand_position', ns + '/true_hand_position') for ns in arms)
    camera = (('camera_rate_hz', float(rate_hz)),) if rate_hz is not None else ()
    for spec in paper_graph(files, csv_path, seed, view_spacing, wait_for, rate_hz):
        if spec.module == 'katana_sm.nodes.arm_sim':
            spec = dataclasses.replace(spec, remaps=spec.remaps + camera_remaps(spec.namespace)
                                       + (('hand_position', 'true_hand_position'),),
                                       parameters=spec.parameters + camera)
        elif spec.module == 'katana_sm.nodes.metrics_recorder':
            spec = dataclasses.replace(spec, remaps=spec.remaps + truth)
        specs.append(spec)
    all_files = (config_file('paper'),) + files
    for namespace in arms:
        specs.append(NodeSpec('katana_sm.nodes.tracker', namespace=namespace,
                              params_files=all_files, remaps=camera_remaps(namespace)))
    return specs


def _with_params_file(values, params_files):
    extra = values.get('params_file')
    return tuple(params_files) + ((extra,) if extra else ())


#: The joints of the Katana 400 6M180 stack's ``arm_controller``, in its order.
STACK_ARM_JOINTS = ARM_CONTROLLER_JOINTS
#: What ``joints:=`` may name instead of a list: the stack's five, or the models' four
#: (a forward controller, or ``arm_sim`` outside its stack emulation).
JOINT_SETS = {'arm_controller': STACK_ARM_JOINTS, 'model': JOINT_NAMES}
#: The trajectory horizon, in control periods, when ``trajectory_horizon_s:=0``. With a
#: point two periods ahead, the first update of a JointTrajectoryController (which
#: commands where the trajectory is one period later) takes the arm one step, as the
#: model asked; with one period it would take it the whole way at once and then half a
#: step a period, a stream of commands whose effect changes with their history.
HORIZON_PERIODS = 2.0
#: The protocols of ``protocol:=``: the paper's (``config/paper.yaml``'s, the code's
#: defaults) or the one shortened for a real arm (``config/arm_protocol.yaml``).
PROTOCOLS = {'paper': (), 'arm': ('arm_protocol',)}

#: The hardware graph's launch arguments: a real arm's ros2_control stack. The defaults
#: are the Katana 400 6M180 stack's (``config/katana_stack.yaml``).
HARDWARE_ARGUMENTS = (
    LaunchArgument('model', 'dsm', 'the strategy (its parameter group): '
                   + ', '.join(s.group for s in STRATEGIES),
                   tuple(s.group for s in STRATEGIES)),
    LaunchArgument('interface', 'trajectory', 'velocity, position or trajectory',
                   ('velocity', 'position', 'trajectory')),
    LaunchArgument('rate_hz', '7.0', "control rate, the arm controller's own", kind=float),
    LaunchArgument('trajectory_horizon_s', '0', "each trajectory point's time from start "
                   f'(0: {HORIZON_PERIODS:g} control periods)', kind=float),
    LaunchArgument('joints', 'arm_controller', "the arm controller's joints, in its order: "
                   "comma-separated names, or arm_controller (the stack's five, wrist roll "
                   'too) or model (the four the models move)'),
    LaunchArgument('variant', '400', 'the Katana: 300 or 400 (6M180)', ('300', '400'),
                   kind=int),
    LaunchArgument('workspace', 'true', 'keep the arm above the table and the hand in its '
                   "box (controller.workspace.*; the task's targets too)", ('true', 'false'),
                   kind=bool),
    LaunchArgument('targets', 'sequence', "the reaching task's targets: sequence (the "
                   "paper's, recorded from the seed) or ball (the tracker's, on "
                   '/target_position)', ('sequence', 'ball')),
    LaunchArgument('protocol', 'paper', "paper (the paper's length) or arm (shortened for a "
                   'real arm: config/arm_protocol.yaml)', tuple(PROTOCOLS)),
    LaunchArgument('joint_states_topic', '/joint_states'),
    LaunchArgument('hand_topic', '/hand_position', "the hand (the camera tracker's)"),
    LaunchArgument('trajectory_topic', '/arm_controller/joint_trajectory'),
    LaunchArgument('velocity_topic', '/forward_velocity_controller/commands'),
    LaunchArgument('position_topic', '/forward_position_controller/commands'),
    LaunchArgument('checkpoint', '', 'model checkpoint to start from and save to'),
    LaunchArgument('thread_priority', '0', 'SCHED_FIFO priority 1-99, as the controller '
                   "manager's (0: normal scheduling)", kind=int),
    WAIT_FOR,
    PARAMS_FILE,
)


def hardware_joints(text):
    """
    Return the joints ``joints:=text`` names: a set's name or comma-separated names.

    :raises ConfigError: naming ``joints`` for an empty or repeated name.
    """
    text = str(text).strip()
    if text in JOINT_SETS:
        return tuple(JOINT_SETS[text])
    names = tuple(n.strip() for n in text.split(','))
    if not text or not all(names):
        raise ConfigError('joints', f"expected {' or '.join(JOINT_SETS)} or comma-separated "
                                    f'joint names, got {text!r}')
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError('joints', f'names {repeated} more than once: {text!r}')
    return names


def trajectory_horizon(values):
    """Return the horizon the hardware graph gives: its argument, or two control periods."""
    return values['trajectory_horizon_s'] or HORIZON_PERIODS / values['rate_hz']


def hardware_graph(values, params_files=(), csv_path=None, seed=None):
    """
    Return the node specs of the hardware graph: the paper's experiment on one real arm.

    The arm's stack (the Katana 400 6M180 ros2_control system, by default) is not
    started: it runs on the arm's machine, in the root namespace, and publishes
    ``/joint_states`` from its joint_state_broadcaster and takes positions through
    its ``arm_controller``, a JointTrajectoryController at 7 Hz over five joints. The
    camera tracker publishes the hand (``/hand_position``) and, with
    ``targets:=ball``, the ball (``/target_position``). The graph is the paper's
    protocol around one controller: the chosen strategy's controller in its
    namespace (``/dsm``), writing a one-point trajectory over the arm controller's
    joints (velocity and position forward controllers are an argument away), the
    babbling, the reaching task and the recorder, all in real time at the arm's
    rate, with the lab's workspace kept. Files: ``config/paper.yaml``,
    ``config/katana_stack.yaml`` (what drives that stack), the protocol's,
    ``params_files`` (``--params``), then the ``params_file`` argument's; the launch
    arguments have the last word.

    :param values: the launch arguments' values (:data:`HARDWARE_ARGUMENTS`).
    :param params_files: parameter files of every node, after the graph's own.
    :param csv_path: where the recorder writes its rows (default: its parameter).
    :param seed: the seed of babbling, reaching task and controller (default the files').
    :raises ConfigError: for a bad ``joints`` argument.
    """
    strategy = by_group(values['model'])
    arm = strategy.namespace.rstrip('/')
    files = ((config_file('paper'), config_file('katana_stack'))
             + tuple(config_file(name) for name in PROTOCOLS[values['protocol']])
             + _with_params_file(values, params_files))
    rate, variant = values['rate_hz'], values['variant']
    parameters = (('mode', 'realtime'), ('controller.interface', values['interface']),
                  ('controller.rate_hz', rate),
                  ('controller.trajectory_horizon_s', trajectory_horizon(values)),
                  ('controller.joints', list(hardware_joints(values['joints']))),
                  ('controller.workspace.enabled', values['workspace']),
                  ('arm.variant', variant),
                  # The names the remaps below start from, whatever a file said.
                  ('trajectory_controller', 'joint_trajectory_controller'),
                  ('velocity_controller', 'forward_velocity_controller'),
                  ('position_controller', 'forward_position_controller'),
                  ('checkpoint', values['checkpoint']),
                  ('thread_priority', values['thread_priority'])) + _seeded(seed)
    remaps = (('joint_states', values['joint_states_topic']),
              ('hand_position', values['hand_topic']),
              ('joint_trajectory_controller/joint_trajectory', values['trajectory_topic']),
              ('forward_velocity_controller/commands', values['velocity_topic']),
              ('forward_position_controller/commands', values['position_topic']),
              ('babble_commands', '/babble_commands'))
    # The other nodes read the arm by its namespace (/dsm/joint_states): there, the stack's.
    joint_states = ((arm + '/joint_states', values['joint_states_topic']),)
    one_arm = (('arms', [strategy.namespace]), ('mode', 'realtime'), ('rate_hz', rate))
    recorder = (('arms', [strategy.namespace]),) + (
        (('csv_path', csv_path),) if csv_path else ())
    return [
        NodeSpec(controller_module(strategy), namespace=strategy.namespace,
                 params_files=files, remaps=remaps, parameters=parameters),
        NodeSpec('katana_sm.nodes.babbling', params_files=files, remaps=joint_states,
                 parameters=one_arm + (('arm.variant', variant),) + _seeded(seed)),
        NodeSpec('katana_sm.nodes.reaching_task', params_files=files, remaps=joint_states,
                 parameters=one_arm + (('arm.variant', variant),
                                       ('targets', values['targets']),
                                       ('workspace.enabled', values['workspace']))
                 + _seeded(seed) + _task_waits_for(_waited(values))),
        NodeSpec('katana_sm.nodes.metrics_recorder', params_files=files,
                 remaps=((arm + '/hand_position', values['hand_topic']),),
                 parameters=recorder),
    ]


def hardware_protocol(protocol='paper', params_files=()):
    """
    Return the protocol the hardware graph's reaching task runs with ``protocol:=protocol``.

    A :class:`~katana_sm.core.protocol.ProtocolConfig` from the ``/reaching_task``
    sections of the graph's files.

    :param params_files: more files after the graph's own, as ``--params`` gives them.
    """
    from katana_sm.core.config import override
    from katana_sm.core.protocol import ProtocolConfig
    from katana_sm.ros.params import read_params_file

    values = {}
    files = ((config_file('paper'), config_file('katana_stack'))
             + tuple(config_file(name) for name in PROTOCOLS[protocol]) + tuple(params_files))
    for path in files:
        for section, found in read_params_file(path).items():
            if section.rstrip('/').split('/')[-1] == 'reaching_task':
                values.update(found)
    fields = {f.name for f in dataclasses.fields(ProtocolConfig)}
    return override(ProtocolConfig(), {k: v for k, v in values.items()
                                       if k.split('.')[0] in fields})


#: Every graph, by name.
GRAPHS = {g.name: g for g in (
    Graph('paper', "the paper's set-up: an arm per strategy, babbling, the reaching task "
                   'and the recorder, in lock-step or real time',
          (PARAMS_FILE, VIEW_SPACING, WAIT_FOR, MODE, RATE),
          lambda values, files, csv_path, seed: paper_graph(
              _with_params_file(values, files), csv_path, seed, values['view_spacing'],
              _waited(values), realtime_hz(values))),
    Graph('demo', "the paper's graph on config/demo.yaml's shortened protocol",
          (PARAMS_FILE, VIEW_SPACING, WAIT_FOR, MODE, RATE),
          lambda values, files, csv_path, seed: paper_graph(
              (config_file('demo'),) + _with_params_file(values, files), csv_path, seed,
              values['view_spacing'], _waited(values), realtime_hz(values))),
    Graph('vision', "the paper's graph with pybullet arms, a camera and a tracker per arm",
          (PARAMS_FILE, VIEW_SPACING, WAIT_FOR, MODE, RATE),
          lambda values, files, csv_path, seed: vision_graph(
              _with_params_file(values, files), csv_path, seed, values['view_spacing'],
              _waited(values), realtime_hz(values))),
    Graph('hardware', "the paper's experiment on one real arm's ros2_control stack, in real "
                      'time: a controller, babbling, the reaching task and the recorder',
          HARDWARE_ARGUMENTS, hardware_graph),
)}


def _described(name):
    if name not in GRAPHS:
        raise ConfigError('graph', f"unknown graph {name!r}; known: {', '.join(GRAPHS)}")
    return GRAPHS[name]


def graph(name, params_files=(), csv_path=None, seed=None, arguments=None):
    """
    Return the specs of graph ``name`` (``paper``, ``demo``, ``vision`` or ``hardware``).

    :param params_files: parameter files applied after the graph's own.
    :param csv_path: where the recorder writes its rows (default: its parameter).
    :param seed: the seed of every seeded node (default: the files').
    :param arguments: the graph's launch arguments, ``{name: text}`` (default theirs).
    :raises ConfigError: for an unknown graph, launch argument or value.
    """
    described = _described(name)
    return described.nodes(described.values(arguments), tuple(params_files), csv_path, seed)


def launch_node(spec):
    """Return the ``launch_ros.actions.Node`` that starts ``spec`` under ``ros2 launch``."""
    from launch_ros.actions import Node

    # Files first, then the spec's own values: the last word, as its -p items are.
    parameters = [str(path) for path in spec.params_files]
    if spec.parameters:
        parameters.append(dict(spec.parameters))
    return Node(package=PACKAGE, executable=spec.executable, name=spec.name,
                namespace=spec.namespace, parameters=parameters,
                remappings=[tuple(pair) for pair in spec.remaps], output='screen')


def launch_description(name):
    """
    Return the ``launch.LaunchDescription`` of graph ``name``, for ``ros2 launch``.

    It declares the graph's launch arguments and, once they are known, starts the
    nodes of :func:`graph` for their values.
    """
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.substitutions import LaunchConfiguration

    described = _described(name)

    def nodes(context):
        given = {a.name: LaunchConfiguration(a.name).perform(context)
                 for a in described.arguments}
        return [launch_node(spec) for spec in graph(name, arguments=given)]

    declared = [DeclareLaunchArgument(a.name, default_value=a.default,
                                      description=a.description,
                                      **({'choices': list(a.choices)} if a.choices else {}))
                for a in described.arguments]
    return LaunchDescription(declared + [OpaqueFunction(function=nodes)])


def demo_protocol():
    """
    Return the harness overrides equal to ``config/demo.yaml``'s reaching task.

    One source for the shortened protocol: the demo graph reads the file as
    parameters, and the harness run it is compared with reads the same values.
    """
    from katana_sm.ros.params import load_params_file

    values = {}
    for name in ('paper', 'demo'):
        values.update(load_params_file(config_file(name), '/reaching_task'))
    overrides = {k: v for k, v in values.items()
                 if k.split('.')[0] in ('steps', 'seed', 'eval', 'tool', 'babble', 'arm')}
    if overrides.get('tool.target_scale') == 0.0:
        overrides['tool.target_scale'] = None
    return overrides
