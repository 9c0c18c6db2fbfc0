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

"""rclpy.node: the Node class, with in-process publishers and subscriptions."""

import collections
import inspect
import sys
import time

from katana_sm.ros import names, params
from rclpy import context as _context
from rclpy.clock import Clock
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import ParameterAlreadyDeclaredException
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

_SEVERITY = {'DEBUG': 10, 'INFO': 20, 'WARN': 30, 'ERROR': 40, 'FATAL': 50}


class RcutilsLogger:
    """Prints like rcutils; throttling and ``once`` are keyed by the caller's line."""

    def __init__(self, name, level='INFO'):
        self.name = name
        self.level = _SEVERITY[level]
        self._sites = {}

    def log(self, message, severity, throttle_duration_sec=None, once=False,
            skip_first=False, **kwargs):
        caller = inspect.currentframe().f_back.f_back
        site = (caller.f_code.co_filename, caller.f_lineno)
        now = time.monotonic()
        seen = self._sites.get(site)
        self._sites[site] = now if seen is None or throttle_duration_sec is None else seen
        if (once and seen is not None) or (skip_first and seen is None):
            return False
        if throttle_duration_sec and seen is not None:
            if now - seen < throttle_duration_sec:
                return False
            self._sites[site] = now
        if _SEVERITY[severity] < self.level:
            return False
        stamp = time.time_ns()
        sys.stderr.write(f'[{severity}] [{stamp // 10**9}.{stamp % 10**9:09d}] '
                         f'[{self.name}]: {message}\n')
        sys.stderr.flush()
        return True

    def debug(self, message, **kwargs):
        return self.log(message, 'DEBUG', **kwargs)

    def info(self, message, **kwargs):
        return self.log(message, 'INFO', **kwargs)

    def warning(self, message, **kwargs):
        return self.log(message, 'WARN', **kwargs)

    warn = warning

    def error(self, message, **kwargs):
        return self.log(message, 'ERROR', **kwargs)

    def fatal(self, message, **kwargs):
        return self.log(message, 'FATAL', **kwargs)


def _qos(qos_profile):
    if isinstance(qos_profile, int):
        return QoSProfile(depth=qos_profile)
    if not isinstance(qos_profile, QoSProfile):
        raise TypeError('Expected QoSProfile or int, but received '
                        f'{type(qos_profile).__name__}')
    return qos_profile


class Publisher:
    def __init__(self, node, msg_type, topic, qos_profile):
        self.msg_type = msg_type
        self.topic_name = topic
        self.qos_profile = qos_profile
        self._context = node.context

    def publish(self, msg):
        if not isinstance(msg, self.msg_type):
            raise TypeError(f'Expected {self.msg_type}, got {type(msg)}')
        with self._context.wake:
            for sub in self._context.subscriptions:
                best_effort_to_reliable = (
                    self.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                    and sub.qos_profile.reliability == ReliabilityPolicy.RELIABLE)
                if sub.topic_name == self.topic_name and not best_effort_to_reliable:
                    if sub.msg_type is not self.msg_type:
                        raise TypeError(f'topic {self.topic_name} has two types')
                    sub.queue.append(msg)
            self._context.wake.notify_all()


class Subscription:
    def __init__(self, node, msg_type, topic, callback, qos_profile):
        self.msg_type = msg_type
        self.topic_name = topic
        self.callback = callback
        self.qos_profile = qos_profile
        self.queue = collections.deque(maxlen=qos_profile.depth or None)

    def execute(self):
        self.callback(self.queue.popleft())


class Timer:
    def __init__(self, callback, timer_period_ns, autostart=True):
        self.callback = callback
        self.timer_period_ns = int(timer_period_ns)
        self._canceled = not autostart
        self.due_ns = time.monotonic_ns() + self.timer_period_ns

    def cancel(self):
        self._canceled = True

    def reset(self):
        self._canceled = False
        self.due_ns = time.monotonic_ns() + self.timer_period_ns

    def is_canceled(self):
        return self._canceled

    def execute(self):
        now = time.monotonic_ns()
        self.due_ns += self.timer_period_ns
        if self.due_ns <= now:
            self.due_ns = now + self.timer_period_ns
        self.callback()


class Node:
    def __init__(self, node_name, *, context=None, cli_args=None, namespace=None,
                 use_global_arguments=True, enable_rosout=True, start_parameter_services=True,
                 parameter_overrides=None, allow_undeclared_parameters=False,
                 automatically_declare_parameters_from_overrides=False):
        self.context = context or _context.default_context
        if not self.context.ok():
            raise RuntimeError('rclpy.init() has not been called')
        ros_args = self.context.ros_args
        self._name = names.validate_node_name(ros_args.node_name or node_name)
        self._namespace = names.validate_namespace(ros_args.namespace or namespace or '/')
        self._remaps = ros_args.remaps
        fqn = self.get_fully_qualified_name()
        self._overrides = params.collect_overrides(ros_args, fqn, self._name)
        for parameter in parameter_overrides or ():
            self._overrides[parameter.name] = parameter.value
        self._allow_undeclared = allow_undeclared_parameters
        self._parameters = {}
        self.subscriptions = []
        self.publishers = []
        self.timers = []
        self._clock = Clock()
        self._logger = RcutilsLogger(fqn[1:].replace('/', '.'),
                                     (ros_args.log_level or 'info').upper()
                                     .replace('WARNING', 'WARN').replace('UNSET', 'INFO'))
        self.declare_parameter('use_sim_time', False)
        self.declare_parameter('start_type_description_service', True)
        if automatically_declare_parameters_from_overrides:
            for name, value in self._overrides.items():
                if name not in self._parameters:
                    self.declare_parameter(name, value)

    # names
    def get_name(self):
        return self._name

    def get_namespace(self):
        return self._namespace

    def get_fully_qualified_name(self):
        return names.fully_qualified_node_name(self._namespace, self._name)

    # parameters
    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        if name in self._parameters:
            raise ParameterAlreadyDeclaredException(f"('{name}',)")
        if name in self._overrides and not ignore_override:
            override = self._overrides[name]
            if value is not None and (Parameter.Type.from_parameter_value(override)
                                      != Parameter.Type.from_parameter_value(value)):
                raise InvalidParameterTypeException(
                    f"Trying to set parameter '{name}' to '{override}' of type "
                    f"'{Parameter.Type.from_parameter_value(override).name}', expecting type "
                    f"'{Parameter.Type.from_parameter_value(value).name}'")
            value = override
        parameter = Parameter(name, value=value)
        self._parameters[name] = parameter
        return parameter

    def declare_parameters(self, namespace, parameters, ignore_override=False):
        prefix = namespace + '.' if namespace else ''
        return [self.declare_parameter(prefix + entry[0], *entry[1:2],
                                       ignore_override=ignore_override)
                for entry in parameters]

    def has_parameter(self, name):
        return name in self._parameters

    def get_parameter(self, name):
        if name in self._parameters:
            return self._parameters[name]
        if self._allow_undeclared:
            return Parameter(name, Parameter.Type.NOT_SET, None)
        raise ParameterNotDeclaredException(name)

    def get_parameters_by_prefix(self, prefix):
        prefix = prefix + '.' if prefix else ''
        return {name[len(prefix):]: parameter for name, parameter in self._parameters.items()
                if name.startswith(prefix)}

    # topics and timers
    def _resolve(self, topic):
        return names.resolve_topic_name(topic, self._namespace, self._name, self._remaps)

    def create_publisher(self, msg_type, topic, qos_profile, *, callback_group=None,
                         event_callbacks=None, qos_overriding_options=None,
                         publisher_class=None):
        publisher = Publisher(self, msg_type, self._resolve(topic), _qos(qos_profile))
        self.publishers.append(publisher)
        return publisher

    def create_subscription(self, msg_type, topic, callback, qos_profile, *,
                            callback_group=None, event_callbacks=None,
                            qos_overriding_options=None, raw=False):
        subscription = Subscription(self, msg_type, self._resolve(topic), callback,
                                    _qos(qos_profile))
        self.subscriptions.append(subscription)
        self.context.subscriptions.append(subscription)
        return subscription

    def create_timer(self, timer_period_sec, callback, callback_group=None, clock=None,
                     autostart=True):
        timer = Timer(callback, timer_period_sec * 1e9, autostart)
        self.timers.append(timer)
        with self.context.wake:
            self.context.wake.notify_all()
        return timer

    def get_logger(self):
        return self._logger

    def get_clock(self):
        return self._clock

    def destroy_node(self):
        for subscription in self.subscriptions:
            if subscription in self.context.subscriptions:
                self.context.subscriptions.remove(subscription)
        self.subscriptions, self.publishers, self.timers = [], [], []
