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

rclpy parses ``--ros-args`` itself (params files, remaps, namespaces). Parameters from
overrides are declared automatically so that the shared :mod:`katana_sm.ros.params`
code checks names and types the same way as on DDS.

One executor per process serves every node: rclpy's ``EventsExecutor`` (C++, in
``rclpy.experimental`` on Jazzy), which dispatches each event as it comes instead of
rebuilding a wait set of every entity in Python before each callback (half the round
trip of the ``SingleThreadedExecutor`` here); ``KATANA_SM_RCLPY_EXECUTOR=single``
gives the ``SingleThreadedExecutor`` instead. SIGINT and SIGTERM are ours, not rclpy's:
rclpy's own handlers shut the context down at once and then raise
``KeyboardInterrupt`` wherever Python happens to be, even inside rclpy's conversion
of a message just taken (which then fails as a ``RuntimeError``) or in a callback
that publishes on the dead context. Ours only ask :func:`spin` to return after the
callback that is running, so a node's ``destroy_node`` still has a live context (to
save a checkpoint, to send a last stop command).
"""

import contextlib
import fcntl
import functools
import importlib
import os
import signal
import tempfile
import threading
import time

from katana_sm.ros import dds_config
from katana_sm.ros.names import normalize_type_name

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
import rclpy.node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

NAME = 'rclpy'
EXECUTOR_ENV = 'KATANA_SM_RCLPY_EXECUTOR'
#: rmw_fastrtps's publication mode (SYNCHRONOUS or ASYNCHRONOUS).
PUBLICATION_MODE_ENV = 'RMW_FASTRTPS_PUBLICATION_MODE'
#: The longest the executor waits before looking at signals and shutdown requests again.
MAX_WAIT_S = 0.1
#: How long a node waits for its turn to be destroyed (see :func:`one_teardown_at_a_time`)
#: before it goes ahead anyway, and how long it then lets discovery settle.
TEARDOWN_TURN_S = 2.0
TEARDOWN_SETTLE_S = 0.02

_executor = None
_stop = threading.Event()

__all__ = ['ExternalShutdownException', 'NAME', 'NodeImpl', 'create_node', 'init',
           'message_type', 'ok', 'release_executor', 'shutdown', 'spin', 'spin_once',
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
        # rclpy keys a log call's context on the line that calls it and refuses a second
        # severity from the same line: one line per severity.
        logger = self._logger
        if level == 'debug':
            logger.debug(text)
        elif level == 'info':
            logger.info(text)
        elif level == 'warning':
            logger.warning(text)
        elif level == 'error':
            logger.error(text)
        else:
            logger.fatal(text)

    def now(self):
        return self.node.get_clock().now().to_msg()

    def now_ns(self):
        return self.node.get_clock().now().nanoseconds

    def destroy(self):
        if _executor is not None:
            _executor.remove_node(self.node)
        with one_teardown_at_a_time():
            self.node.destroy_node()


def teardown_lock_path():
    """Return the lock file of this user's processes on this ``ROS_DOMAIN_ID``."""
    domain = os.environ.get('ROS_DOMAIN_ID', '').strip() or '0'
    return os.path.join(tempfile.gettempdir(),
                        f'katana_sm-{os.getuid()}-domain{domain}-teardown.lock')


@contextlib.contextmanager
def one_teardown_at_a_time(turn_s=None, settle_s=None):
    """
    Destroy nodes one process at a time, on this machine and ``ROS_DOMAIN_ID``.

    Why: destroying the last node of a process deletes its Fast DDS participant, and
    Fast DDS 2.14.5 (the Jazzy wheels') deadlocks when that deletion meets one of the
    participant's discovery callbacks still running, which a peer that is leaving at the
    same moment starts (a peer's endpoints or participant removed). When a whole graph
    stops at once (Ctrl-C, a launcher's SIGINT to every node) that happened here in
    about 2 % of 12-participant roll calls: one process stuck for good in
    ``destroy_node``, the GIL held. Taking turns on a lock file (``flock``, released by
    the kernel however the holder ends), a process deletes its participant while its
    peers hold still, after ``settle_s`` for the callbacks of the one before to end.
    A turn that does not come within ``turn_s`` (a holder stuck for another reason)
    is not waited for longer.
    """
    turn_s = TEARDOWN_TURN_S if turn_s is None else turn_s
    settle_s = TEARDOWN_SETTLE_S if settle_s is None else settle_s
    fd = None
    try:
        fd = os.open(teardown_lock_path(), os.O_RDWR | os.O_CREAT, 0o600)
        end = time.monotonic() + turn_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > end:
                    break
                time.sleep(0.005)
        time.sleep(settle_s)
    except OSError:
        pass  # no lock file to be had (a read-only /tmp): destroy as before
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)


@functools.lru_cache(maxsize=None)
def message_type(name):
    """Return rclpy's generated class, e.g. ``sensor_msgs.msg.JointState`` (looked up once)."""
    package, _, type_name = normalize_type_name(name).split('/')
    try:
        module = importlib.import_module(package + '.msg')
        return getattr(module, type_name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {name!r}: {package}.msg.{type_name} cannot be '
                         f'imported (is {package} installed and sourced?)') from None


def init(args=None):
    """Initialise rclpy's default context (loopback unless opted out; no signal handlers)."""
    global _executor
    # Loopback unless KATANA_SM_DDS_RANGE=subnet, as on the DDS backend: Fast DDS reads
    # its profile when the first participant is made, i.e. here.
    dds_config.apply_to_this_process()
    # Fast DDS sends from the publishing thread rather than from its own: measured here,
    # the paced round trip's p50 0.13-0.19 ms shorter and its p99 halved. Yours wins.
    os.environ.setdefault(PUBLICATION_MODE_ENV, 'SYNCHRONOUS')
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    _stop.clear()
    _executor = make_executor()


def make_executor(kind=None):
    """
    Return the executor of this process (``events`` by default, or ``single``).

    :param kind: default ``KATANA_SM_RCLPY_EXECUTOR``, else ``events``.
    :raises ValueError: for another name.
    """
    kind = (kind or os.environ.get(EXECUTOR_ENV, '').strip().lower() or 'events')
    if kind == 'single':
        return SingleThreadedExecutor()
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    raise ValueError(f"{EXECUTOR_ENV}={kind!r}: expected 'events' or 'single'")


def create_node(node_name):
    impl = NodeImpl(node_name)
    _executor.add_node(impl.node)
    return impl


def ok():
    return rclpy.ok() and not _stop.is_set()


def spin(impl=None):
    """Run every node's callbacks until :func:`shutdown`, SIGINT or SIGTERM."""
    handlers = {}

    def on_signal(signum, frame):
        shutdown()

    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            handlers[signum] = signal.signal(signum, on_signal)
    try:
        while ok():
            _executor.spin_once(timeout_sec=MAX_WAIT_S)
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


def spin_once(impl=None, timeout_s=MAX_WAIT_S):
    """Wait for work (at most ``timeout_s``) and run one ready callback of any node."""
    _executor.spin_once(timeout_sec=timeout_s)


def shutdown():
    """Ask :func:`spin` to return after the running callback (safe from any thread)."""
    _stop.set()
    if _executor is not None:
        _executor.wake()


def release_executor():
    """
    Shut the executor down while every node is still alive; safe to call twice.

    The ``EventsExecutor`` takes a removed node's entities off its books only at its
    next spin or at its shutdown, and its shutdown drops its references to them. When
    those references are the last (the node destroyed already), the node's handles are
    finalised right there, with the GIL held: the last node's participant is deleted,
    and Fast DDS waits for any listener callback in flight, which may be one of this
    executor's (a peer leaving, a match lost) waiting in turn. Seen here once in about
    700 process exits of a 12-participant roll call, for ever. Shut down first, with the
    nodes alive, the executor unregisters every callback and finalises nothing; the
    nodes are destroyed afterwards with no callback of ours left in rmw.
    """
    global _executor
    _stop.set()
    executor, _executor = _executor, None
    if executor is not None:
        executor.shutdown(timeout_sec=1.0)


def try_shutdown():
    """Shut the executor and rclpy's context down; safe to call twice."""
    release_executor()
    rclpy.try_shutdown()
