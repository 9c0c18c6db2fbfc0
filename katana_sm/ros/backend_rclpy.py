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
"""

import importlib

from katana_sm.ros.names import normalize_type_name

import rclpy
from rclpy.executors import ExternalShutdownException
import rclpy.node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

NAME = 'rclpy'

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
    rclpy.init(args=args)


def create_node(node_name):
    return NodeImpl(node_name)


def ok():
    return rclpy.ok()


def spin(impl):
    rclpy.spin(impl.node)


def spin_once(impl, timeout_s=0.1):
    rclpy.spin_once(impl.node, timeout_sec=timeout_s)


def shutdown():
    rclpy.try_shutdown()


def try_shutdown():
    rclpy.try_shutdown()
