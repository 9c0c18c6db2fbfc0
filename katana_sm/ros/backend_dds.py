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
The Cyclone DDS backend: ROS 2 wire conventions without ROS 2 installed.

One participant per process (as rmw_cyclonedds has one per context), configured by
:mod:`katana_sm.ros.dds_config` (loopback unless opted out). Each publisher is a
DataWriter on ``rt/<topic>``; each subscription a DataReader whose read condition sits
in one WaitSet. :func:`spin` is a single-threaded executor: it waits on that WaitSet
until data arrives or the next timer is due, then runs callbacks one at a time.
SIGINT and SIGTERM end :func:`spin` cleanly.
"""

import signal
import sys
import threading
import time

from cyclonedds.core import GuardCondition, InstanceState, ReadCondition
from cyclonedds.core import SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from katana_sm.ros import dds_config, msg, names, params
from katana_sm.ros.msg.builtin_interfaces import Time
from katana_sm.ros.msg.rmw_dds_common import Gid, NodeEntitiesInfo, ParticipantEntitiesInfo

NAME = 'dds'
#: The longest the executor sleeps in C before looking at signals again.
MAX_WAIT_S = 0.1
_LEVELS = {'debug': 10, 'info': 20, 'warn': 30, 'warning': 30, 'error': 40, 'fatal': 50,
           'unset': 20}

_context = None
#: The DDS topic (no ``rt/`` prefix) on which ROS 2 participants describe their nodes.
DISCOVERY_TOPIC = 'ros_discovery_info'


class ExternalShutdownException(Exception):
    """The context was shut down while spinning (mirrors rclpy.executors')."""


def discovery_qos():
    """Return the QoS of ``ros_discovery_info`` (rmw_dds_common's: the last sample kept)."""
    return endpoint_qos(ParticipantEntitiesInfo, 1, True, transient_local=True)


def endpoint_qos(msg_class, depth, reliable, transient_local=False):
    """
    Return the QoS of a writer or reader, as rmw_cyclonedds makes it on Jazzy.

    :param depth: keep-last history depth.
    :param reliable: reliable (rclpy's default) or best effort (sensor data).
    :param transient_local: keep the last ``depth`` samples for late joiners (rclpy's
        default is volatile).
    """
    if int(depth) < 1:
        raise ValueError(f'depth must be >= 1, got {depth!r}')
    reliability = (Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
                   if reliable else Policy.Reliability.BestEffort)
    durability = Policy.Durability.TransientLocal if transient_local else \
        Policy.Durability.Volatile
    user_data = f'typehash={msg_class.__ros_type_hash__};'.encode('ascii')
    return Qos(reliability, durability, Policy.History.KeepLast(int(depth)),
               Policy.DataRepresentation(use_cdrv0_representation=True),
               Policy.Userdata(user_data))


class Context:
    """
    Process-wide DDS state: the parsed command line, the participant, the WaitSet.

    :param args: the command line (as ``sys.argv``; only ``--ros-args`` sections count),
        or None for ``sys.argv``.
    """

    def __init__(self, args=None):
        self.ros_args = names.parse_ros_args(sys.argv if args is None else args)
        self.domain_id = dds_config.domain_id()
        xml = dds_config.config_xml()
        # Creating the domain first makes our XML, not CYCLONEDDS_URI, configure it.
        self.domain = Domain(self.domain_id, xml) if xml else None
        self.participant = DomainParticipant(
            self.domain_id, qos=Qos(Policy.Userdata(b'enclave=/;')))
        self.waitset = WaitSet(self.participant)
        self.guard = GuardCondition(self.participant)
        self.waitset.attach(self.guard)
        self.topics = {}
        self.nodes = []
        self.log_level = _LEVELS[self.ros_args.log_level or 'info']
        self._shutdown = threading.Event()
        # What rmw_cyclonedds tells other participants of its nodes, so that
        # `ros2 node list` on a ROS 2 machine sees ours too.
        self._graph_writer = DataWriter(
            self.participant, self.topic(DISCOVERY_TOPIC, ParticipantEntitiesInfo),
            qos=discovery_qos())
        self.gid = self.participant.guid.bytes

    def publish_graph(self):
        """Publish this participant's nodes and their readers and writers (their GIDs)."""
        self._graph_writer.write(ParticipantEntitiesInfo(
            gid=Gid(data=self.gid),
            node_entities_info_seq=[NodeEntitiesInfo(
                node_namespace=node.namespace, node_name=node.name,
                reader_gid_seq=[Gid(data=sub.gid) for sub in node.subscriptions],
                writer_gid_seq=[Gid(data=pub.gid) for pub in node.publishers])
                for node in self.nodes]))

    def topic(self, dds_name, msg_class):
        """Return the DDS topic ``dds_name`` of ``msg_class``, creating it once."""
        existing = self.topics.get(dds_name)
        if existing is not None:
            if existing.data_type is not msg_class:
                raise TypeError(f'topic {dds_name[2:]!r} already has type '
                                f'{existing.data_type.__ros_type__}, not {msg_class.__ros_type__}')
            return existing
        topic = Topic(self.participant, dds_name, msg_class)
        self.topics[dds_name] = topic
        return topic

    def ok(self):
        return not self._shutdown.is_set()

    def request_shutdown(self):
        """Make :func:`spin` return; safe from callbacks, threads and signal handlers."""
        self._shutdown.set()
        self.guard.set(True)

    def close(self):
        """
        Delete the DDS entities now rather than when the garbage collector gets to them.

        A traceback that keeps them alive would otherwise keep the domain, and a new
        context on the same domain id in this process would fail. Deleting twice is
        harmless (cyclonedds forgets an entity once deleted).
        """
        for entity in [self.waitset, self.guard, self._graph_writer, *self.topics.values(),
                       self.participant, self.domain]:
            if entity is not None:
                entity.__del__()
        self.topics = {}


class Publisher:
    """A DataWriter on ``rt/<topic>``; :meth:`publish` checks the message type."""

    def __init__(self, context, msg_class, topic_name, depth, reliable):
        self.msg_class = msg_class
        self.topic_name = topic_name
        topic = context.topic(names.dds_topic_name(topic_name), msg_class)
        self._writer = DataWriter(context.participant, topic,
                                  qos=endpoint_qos(msg_class, depth, reliable))
        self.gid = self._writer.guid.bytes

    def publish(self, message):
        if not isinstance(message, self.msg_class):
            raise TypeError(f'publisher on {self.topic_name!r} takes '
                            f'{self.msg_class.__ros_type__}, got {type(message).__name__}')
        self._writer.write(message)

    def get_subscription_count(self):
        """Return how many readers are matched (as rclpy's ``Publisher``)."""
        return len(self._writer.get_matched_subscriptions()) if self._writer else 0

    def destroy(self):
        self._writer = None


class Subscription:
    """A DataReader whose read condition is in the context's WaitSet."""

    def __init__(self, context, msg_class, topic_name, callback, depth, reliable):
        self.msg_class = msg_class
        self.topic_name = topic_name
        self.callback = callback
        self.depth = int(depth)
        topic = context.topic(names.dds_topic_name(topic_name), msg_class)
        self._reader = DataReader(context.participant, topic,
                                  qos=endpoint_qos(msg_class, depth, reliable))
        self.gid = self._reader.guid.bytes
        self._condition = ReadCondition(
            self._reader, SampleState.NotRead | ViewState.Any | InstanceState.Any)
        self._waitset = context.waitset
        self._waitset.attach(self._condition)

    def take(self):
        """Return the messages waiting (at most ``depth``), oldest first."""
        if self._reader is None:
            return []
        samples = self._reader.take(N=self.depth)
        return [s for s in samples if not isinstance(s, InvalidSample)]

    def destroy(self):
        if self._reader is not None:
            self._waitset.detach(self._condition)
            self._reader = None


class Timer:
    """A periodic timer on the monotonic clock; missed periods are skipped, as in rcl."""

    def __init__(self, period_s, callback):
        if not period_s > 0:
            raise ValueError(f'timer period must be > 0 s, got {period_s!r}')
        self.period_s = float(period_s)
        self.callback = callback
        self.next_due = time.monotonic() + self.period_s
        self.cancelled = False

    def cancel(self):
        self.cancelled = True

    def reset(self):
        self.cancelled = False
        self.next_due = time.monotonic() + self.period_s

    def is_canceled(self):
        return self.cancelled

    def advance(self, now):
        self.next_due += self.period_s
        if self.next_due <= now:
            missed = int((now - self.next_due) // self.period_s) + 1
            self.next_due += missed * self.period_s


class NodeImpl:
    """What :class:`katana_sm.ros.interface.Node` drives on this backend."""

    #: parameters the middleware declares itself (never "unknown").
    builtin_parameters = ('use_sim_time',)

    def __init__(self, context, node_name):
        self.context = context
        ros_args = context.ros_args
        self.name = names.validate_node_name(ros_args.node_name or node_name)
        self.namespace = ros_args.namespace or '/'
        self.fully_qualified_name = names.fully_qualified_node_name(self.namespace, self.name)
        self.logger_name = self.fully_qualified_name[1:].replace('/', '.')
        self.overrides = params.collect_overrides(ros_args, self.fully_qualified_name,
                                                  self.name)
        self.publishers = []
        self.subscriptions = []
        self.timers = []
        context.nodes.append(self)
        context.publish_graph()

    def resolve(self, topic):
        return names.resolve_topic_name(topic, self.namespace, self.name,
                                        self.context.ros_args.remaps)

    def declare_parameter(self, name, value):
        """Nothing to tell a parameter server here."""

    def create_publisher(self, msg_class, topic, depth, reliable):
        pub = Publisher(self.context, msg_class, self.resolve(topic), depth, reliable)
        self.publishers.append(pub)
        self.context.publish_graph()
        return pub

    def create_subscription(self, msg_class, topic, callback, depth, reliable):
        sub = Subscription(self.context, msg_class, self.resolve(topic), callback, depth,
                           reliable)
        self.subscriptions.append(sub)
        self.context.publish_graph()
        return sub

    def create_timer(self, period_s, callback):
        timer = Timer(period_s, callback)
        self.timers.append(timer)
        self.context.guard.set(True)  # the executor recomputes its next deadline
        return timer

    def log(self, level, text):
        if _LEVELS[level] < self.context.log_level:
            return
        stamp = time.time_ns()
        tag = {'warning': 'WARN'}.get(level, level.upper())
        # One write per line, so lines of processes sharing a terminal do not interleave.
        sys.stderr.write(f'[{tag}] [{stamp // 10**9}.{stamp % 10**9:09d}] '
                         f'[{self.logger_name}]: {text}\n')
        sys.stderr.flush()

    def now(self):
        stamp = time.time_ns()
        return Time(sec=stamp // 10**9, nanosec=stamp % 10**9)

    def now_ns(self):
        return time.time_ns()

    def destroy(self):
        for sub in self.subscriptions:
            sub.destroy()
        for pub in self.publishers:
            pub.destroy()
        self.subscriptions, self.publishers, self.timers = [], [], []
        if self in self.context.nodes:
            self.context.nodes.remove(self)
            self.context.publish_graph()


def message_type(name):
    return msg.message_class(name)


def init(args=None):
    """Create the process's context (once); ``args`` is a full ``sys.argv``-style list."""
    global _context
    if _context is not None and _context.ok():
        raise RuntimeError('the DDS backend is already initialised in this process')
    _context = Context(args)
    return _context


def context():
    if _context is None:
        raise RuntimeError('the DDS backend is not initialised: call run() or init() first')
    return _context


def create_node(node_name):
    return NodeImpl(context(), node_name)


def ok():
    return _context is not None and _context.ok()


def spin_once(impl=None, timeout_s=MAX_WAIT_S):
    """
    Wait for data or a due timer (at most ``timeout_s``), then run what is ready.

    Every node of the context is served, whichever ``impl`` is given (as one executor).

    :return: the number of callbacks run.
    """
    ctx = context()
    nodes = list(ctx.nodes)
    now = time.monotonic()
    timers = [t for n in nodes for t in n.timers if not t.cancelled]
    deadline = min([now + timeout_s] + [t.next_due for t in timers])
    if deadline > now:
        ctx.waitset.wait(duration(seconds=deadline - now))
    ctx.guard.take()
    if not ctx.ok():
        return 0
    count = 0
    for node in nodes:
        for sub in list(node.subscriptions):
            for message in sub.take():
                sub.callback(message)
                count += 1
    now = time.monotonic()
    for node in nodes:
        for timer in list(node.timers):
            if not timer.cancelled and timer.next_due <= now:
                timer.advance(now)
                timer.callback()
                count += 1
    return count


def spin(impl=None):
    """Run every node's callbacks until shutdown (:func:`shutdown`, SIGINT or SIGTERM)."""
    ctx = context()
    handlers = {}

    def on_signal(signum, frame):
        ctx.request_shutdown()

    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            handlers[signum] = signal.signal(signum, on_signal)
    try:
        while ctx.ok():
            spin_once(timeout_s=MAX_WAIT_S)
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


def shutdown():
    """Request shutdown: :func:`spin` returns after the callback that is running."""
    if _context is not None:
        _context.request_shutdown()


def release_executor():
    """Nothing to do: :func:`spin` dispatches in this thread (rclpy's backend needs it)."""


def try_shutdown():
    """Shut the context down and release the participant; safe to call twice."""
    global _context
    if _context is None:
        return
    context, _context = _context, None
    context.request_shutdown()
    for node in list(context.nodes):
        node.destroy()
    context.close()
