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
The rclpy backend (ROS 2 Jazzy): a thin adapter over :class:`rclpy.node.Node`.

rclpy parses ``--ros-args`` itself (params files, remaps, namespaces) and owns the
executor. Parameters from overrides are declared automatically so that the shared
:mod:`katana_sm.ros.params` code checks names and types the same way as on DDS.

SIGINT and SIGTERM end :func:`spin` as on the DDS backend, with the context still
up, so that a node can still publish on its way out (a controller commands its arm
to stop). rclpy's own handlers would shut the context down inside the signal,
after which no publisher can publish: :func:`init` asks rclpy for none, and
:func:`spin` installs its own, waking at least every :data:`MAX_WAIT_S`.
"""

import importlib
import signal
import threading

from katana_sm.ros.names import normalize_type_name

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
import rclpy.node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

NAME = 'rclpy'
#: The longest the executor waits before looking at signals again (s).
MAX_WAIT_S = 0.1
_stop = threading.Event()

__all__ = ['ExternalShutdownException', 'NAME', 'NodeImpl', 'create_node', 'init',
           'message_type', 'ok', 'shutdown', 'spin', 'spin_once',
           'try_shutdown']


def qos_profile(depth, reliable):
    """Return rclpy's default profile (reliable, volatile, keep last) or best effort."""
    if int(depth) < 1:
        raise ValueError(f'depth must be >= 1, got {depth!r}')
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE)


class NodeImpl:
    """What :class:`katana_sm.ros.interface.Node` drives on rclpy."""

    #: parameters rclpy declares itself (never "unknown").
    builtin_parameters = ('use_sim_time', 'start_type_description_service')

    def __init__(self, node_name):
        self.node = rclpy.node.Node(
            node_name, allow_undeclared_parameters=True,
            automatically_declare_parameters_from_overrides=True)
        self.name = self.node.get_name()
        self.namespace = self.node.get_namespace()
        self.fully_qualified_name = self.node.get_fully_qualified_name()
        self._logger = self.node.get_logger()
        self.overrides = {
            name: parameter.value
            for name, parameter in self.node.get_parameters_by_prefix('').items()
            if name not in self.builtin_parameters and not name.startswith('qos_overrides.')}

    def declare_parameter(self, name, value):
        # Overrides are declared already; the rest become visible to `ros2 param`.
        if not self.node.has_parameter(name):
            self.node.declare_parameter(name, value)

    def create_publisher(self, msg_class, topic, depth, reliable):
        return self.node.create_publisher(msg_class, topic, qos_profile(depth, reliable))

    def create_subscription(self, msg_class, topic, callback, depth, reliable):
        return self.node.create_subscription(msg_class, topic, callback,
                                             qos_profile(depth, reliable))

    def create_timer(self, period_s, callback):
        return self.node.create_timer(period_s, callback)

    def log(self, level, text):
        getattr(self._logger, level)(text)

    def now(self):
        return self.node.get_clock().now().to_msg()

    def now_ns(self):
        return self.node.get_clock().now().nanoseconds

    def destroy(self):
        self.node.destroy_node()


def message_type(name):
    """Return rclpy's generated class, e.g. ``sensor_msgs.msg.JointState``."""
    package, _, type_name = normalize_type_name(name).split('/')
    try:
        module = importlib.import_module(package + '.msg')
        return getattr(module, type_name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {name!r}: {package}.msg.{type_name} cannot be '
                         f'imported (is {package} installed and sourced?)') from None


def init(args=None):
    _stop.clear()
    # No rclpy signal handlers: they would shut the context down before a node's
    # last messages (a controller's stop) are out. spin() handles the signals.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def create_node(node_name):
    return NodeImpl(node_name)


def ok():
    return rclpy.ok() and not _stop.is_set()


def spin(impl):
    """Run the node's callbacks until :func:`shutdown`, SIGINT or SIGTERM."""
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            handlers[signum] = signal.signal(signum, lambda signum, frame: _stop.set())
    executor = SingleThreadedExecutor(context=impl.node.context)
    executor.add_node(impl.node)
    try:
        while ok():
            executor.spin_once(timeout_sec=MAX_WAIT_S)
    finally:
        executor.remove_node(impl.node)
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


def spin_once(impl, timeout_s=0.1):
    rclpy.spin_once(impl.node, timeout_sec=timeout_s)


def shutdown():
    """Ask :func:`spin` to return; the context stays up until :func:`try_shutdown`."""
    _stop.set()


def try_shutdown():
    rclpy.try_shutdown()
