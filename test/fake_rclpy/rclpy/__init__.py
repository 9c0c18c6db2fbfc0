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
A small stand-in for rclpy (ROS 2 Jazzy API), for tests on machines without ROS 2.

It follows the documented Jazzy API for what katana_sm uses: ``init``, ``shutdown``,
``try_shutdown``, ``ok``, ``spin``, ``spin_once``, :class:`rclpy.node.Node`, QoS,
parameters, timers, loggers and clocks. Messages are delivered in-process. The
``--ros-args`` parsing reuses :mod:`katana_sm.ros.names` and ``params`` (a shortcut:
real rclpy has rcl do it). On init, SIGTERM shuts the context down as rclpy's
signal handler does; SIGINT raises KeyboardInterrupt.
"""

import signal

from rclpy import context as _context
from rclpy.context import Context  # noqa: F401
from rclpy.executors import SingleThreadedExecutor

__all__ = ['init', 'shutdown', 'try_shutdown', 'ok', 'spin', 'spin_once',
           'get_default_context', 'create_node']


def get_default_context():
    return _context.default_context


def init(*, args=None, context=None, domain_id=None, signal_handler_options=None):
    context = context or _context.default_context
    context.init(args)
    if signal_handler_options is None or signal_handler_options & 2:  # ALL or SIGTERM
        signal.signal(signal.SIGTERM, lambda signum, frame: context.try_shutdown())


def shutdown(*, context=None, uninstall_handlers=None):
    (context or _context.default_context).shutdown()


def try_shutdown(*, context=None, uninstall_handlers=None):
    (context or _context.default_context).try_shutdown()


def ok(*, context=None):
    return (context or _context.default_context).ok()


def create_node(node_name, **kwargs):
    from rclpy.node import Node
    return Node(node_name, **kwargs)


def spin(node, executor=None):
    executor = executor or SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while executor.context.ok():
            executor.spin_once()
    finally:
        executor.remove_node(node)


def spin_once(node, *, executor=None, timeout_sec=None):
    executor = executor or SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        executor.spin_once(timeout_sec=timeout_sec)
    finally:
        executor.remove_node(node)
