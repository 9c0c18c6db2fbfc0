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
The node interface: a thin adapter over rclpy (ROS 2 Jazzy) that every node module uses.

A node is a :class:`Node` subclass whose ``__init__`` declares its parameters and builds
its publishers, subscriptions and timers; its module's ``main(args)`` calls
``run(MyNode, args)``. The adapter adds typed parameters with unknown keys refused
(:mod:`katana_sm.ros.params`), a per-input log throttle, one executor per process, and a
way out that cannot hang (docs/middleware.md, "The way out"). Where rclpy is missing this
module still imports and the first use raises :class:`RclpyMissing`.
"""

import contextlib
import faulthandler
import fcntl
import functools
import importlib
import os
import signal
import sys
import tempfile
import threading
import time

from katana_sm.core.checkpoint import CheckpointError
from katana_sm.core.config import ConfigError
from katana_sm.ros import dds_config, params

try:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    import rclpy.node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    _RCLPY_ERROR = None
except ImportError as err:  # the graph cannot run here; the rest of the package can
    _RCLPY_ERROR = err

    class ExternalShutdownException(Exception):
        """Stands for rclpy's, so that ``except`` clauses naming it still compile."""

EXECUTOR_ENV = 'KATANA_SM_RCLPY_EXECUTOR'
PUBLICATION_MODE_ENV = 'RMW_FASTRTPS_PUBLICATION_MODE'
#: The longest a node's way out may take before the process dumps its stacks, status 1.
TEARDOWN_DEADLINE_S = 30.0
MAX_WAIT_S = 0.1
#: How long a node waits for its turn to be destroyed, then lets discovery settle.
TEARDOWN_TURN_S = 2.0
TEARDOWN_SETTLE_S = 0.02
RCLPY_HINT = ("the node graph needs rclpy (ROS 2 Jazzy): pip install 'katana_sm[ros]' "
              '(wheels for CPython 3.10-3.13 on Linux x86_64), or source '
              '/opt/ros/jazzy/setup.bash, or a RoboStack environment elsewhere')

_executor = None
_stop = threading.Event()


class RclpyMissing(ImportError):
    """rclpy cannot be imported here; the message says how to get it."""


def rclpy_missing():
    """Return why rclpy cannot be imported here (a sentence), or None where it can."""
    return None if _RCLPY_ERROR is None else f'{RCLPY_HINT} ({_RCLPY_ERROR})'


def _require_rclpy():
    if _RCLPY_ERROR is not None:
        raise RclpyMissing(rclpy_missing())


@functools.lru_cache(maxsize=None)
def message_type(name):
    """Return rclpy's class of ``'pkg/msg/Type'`` (or ``'pkg/Type'``); ValueError if none."""
    parts = str(name).split('/')
    if len(parts) == 2:
        parts.insert(1, 'msg')
    if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
        raise ValueError(f"message type {name!r}: expected 'pkg/msg/Type'")
    package, _, type_name = parts
    try:
        return getattr(importlib.import_module(package + '.msg'), type_name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {name!r}: {package}.msg.{type_name} cannot be '
                         f'imported (is {package} installed and sourced?)') from None


def qos_profile(depth, reliable, latched=False):
    """Return keep-last ``depth``, reliable or best effort, volatile or transient local."""
    if int(depth) < 1:
        raise ValueError(f'depth must be >= 1, got {depth!r}')
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(depth),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _level(level):
    def log(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log(level, text, throttle_duration_sec, once, throttle_key)
    return log


class Logger:
    """
    A node's logger, as rclpy's (``throttle_duration_sec``, ``once``) plus ``throttle_key``.

    ``throttle_key`` splits a call site's throttle (one per input, so that a bad stream
    does not silence the warnings about another). Each call returns whether it emitted.

    :param emit: ``emit(level, text)``, which writes the line.
    """

    def __init__(self, emit):
        self._emit = emit
        self._last = {}

    def _log(self, level, text, throttle_duration_sec, once, throttle_key):
        if throttle_duration_sec or once:
            caller = sys._getframe(2)
            site = (caller.f_code.co_filename, caller.f_lineno, throttle_key)
            now, last = time.monotonic(), self._last.get(site)
            if last is not None and (once or now - last < throttle_duration_sec):
                return False
            self._last[site] = now
        self._emit(level, str(text))
        return True

    debug, info, warning = _level('debug'), _level('info'), _level('warning')
    error, fatal = _level('error'), _level('fatal')


def _rcl_emit(logger):
    # rclpy refuses a second severity from one line of code: one line per severity.
    emits = {'debug': lambda text: logger.debug(text),
             'info': lambda text: logger.info(text),
             'warning': lambda text: logger.warning(text),
             'error': lambda text: logger.error(text),
             'fatal': lambda text: logger.fatal(text)}
    return lambda level, text: emits[level](text)


class Node:
    """
    Base class of every katana_sm node: an :class:`rclpy.node.Node` (``ros_node``) behind it.

    :param node_name: the default name (``-r __node:=other`` renames it).
    """

    #: parameters rclpy declares itself (never "unknown").
    builtin_parameters = ('use_sim_time', 'start_type_description_service')

    def __init__(self, node_name):
        _require_rclpy()
        self.ros_node = rclpy.node.Node(
            node_name, allow_undeclared_parameters=True,
            automatically_declare_parameters_from_overrides=True)
        if _executor is not None:
            _executor.add_node(self.ros_node)
        overrides = {
            name: parameter.value
            for name, parameter in self.ros_node.get_parameters_by_prefix('').items()
            if name not in self.builtin_parameters and not name.startswith('qos_overrides.')}
        self._parameters = params.ParameterTable(overrides, self.builtin_parameters)
        self.logger = Logger(_rcl_emit(self.ros_node.get_logger()))
        self._destroyed = False
        #: True once run() built the node and checked its parameters (a node that did
        #: not start writes nothing on its way out).
        self.started = False

    @property
    def name(self):
        return self.ros_node.get_name()

    @property
    def namespace(self):
        return self.ros_node.get_namespace()

    @property
    def fully_qualified_name(self):
        return self.ros_node.get_fully_qualified_name()

    def declare_parameter(self, name, default):
        """Declare ``name`` (typed as ``default``); return its value; ConfigError naming it."""
        value = self._parameters.declare(name, default)
        if value != [] and not self.ros_node.has_parameter(name):  # [] has no ROS type
            self.ros_node.declare_parameter(name, value)
        return value

    def declare_parameters(self, defaults):
        """Declare every ``{name: default}``; return ``{name: value}``."""
        return {name: self.declare_parameter(name, default)
                for name, default in defaults.items()}

    def declare_config(self, config, prefix=''):
        """Declare every field of a config dataclass (``prefix`` + dotted name); return it."""
        values = self.declare_parameters(params.flat_defaults(config, prefix))
        return params.apply_values(config, values, prefix)

    def check_parameters(self):
        """Raise ConfigError for an override no declaration claimed (run() calls it)."""
        self._parameters.check_unknown()

    def message_type(self, name):
        return message_type(name)

    def create_publisher(self, msg_type, topic, depth=10, reliable=True, latched=False):
        """Return an rclpy publisher; ``msg_type`` a class or a type name."""
        return self.ros_node.create_publisher(_msg_class(msg_type), topic,
                                              qos_profile(depth, reliable, latched))

    def create_subscription(self, msg_type, topic, callback, depth=10, reliable=True,
                            latched=False, raw=False):
        """Subscribe ``callback(msg)`` (``raw``: the serialized CDR) to ``topic``."""
        return self.ros_node.create_subscription(_msg_class(msg_type), topic, callback,
                                                 qos_profile(depth, reliable, latched),
                                                 raw=raw)

    def create_timer(self, period_s, callback):
        return self.ros_node.create_timer(period_s, callback)

    def now(self):
        return self.ros_node.get_clock().now().to_msg()

    def now_s(self):
        return self.ros_node.get_clock().now().nanoseconds * 1e-9

    def destroy_node(self):
        """Release the node; a subclass may extend it (e.g. to save a checkpoint)."""
        if not self._destroyed:
            self._destroyed = True
            if _executor is not None:
                _executor.remove_node(self.ros_node)
            with one_teardown_at_a_time():
                self.ros_node.destroy_node()


def _msg_class(msg_type):
    return message_type(msg_type) if isinstance(msg_type, str) else msg_type


def teardown_lock_path():
    """Return the lock file of this user's processes on this ``ROS_DOMAIN_ID``."""
    domain = os.environ.get('ROS_DOMAIN_ID', '').strip() or '0'
    return os.path.join(tempfile.gettempdir(),
                        f'katana_sm-{os.getuid()}-domain{domain}-teardown.lock')


@contextlib.contextmanager
def one_teardown_at_a_time(turn_s=TEARDOWN_TURN_S, settle_s=TEARDOWN_SETTLE_S):
    """Destroy nodes one process at a time (a Fast DDS 2.14 deadlock, docs/middleware.md)."""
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
                    break  # a holder stuck for another reason is not waited for
                time.sleep(0.005)
        time.sleep(settle_s)
    except OSError:
        pass  # no lock file to be had (a read-only /tmp): destroy without a turn
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)


def make_executor(kind=None):
    """Return an ``events`` (default) or ``single`` executor (``KATANA_SM_RCLPY_EXECUTOR``)."""
    kind = (kind or os.environ.get(EXECUTOR_ENV, '').strip().lower() or 'events')
    if kind == 'single':
        return SingleThreadedExecutor()
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    raise ValueError(f"{EXECUTOR_ENV}={kind!r}: expected 'events' or 'single'")


def init(args=None):
    """Initialise rclpy (loopback DDS, no signal handlers of its own) and the executor."""
    global _executor
    _require_rclpy()
    dds_config.apply_to_this_process()  # before the first participant reads the profile
    # Sending from the publishing thread: the paced round trip's p99 halved here.
    os.environ.setdefault(PUBLICATION_MODE_ENV, 'SYNCHRONOUS')
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    _stop.clear()
    _executor = make_executor()


def ok():
    """Return whether the context is alive and no stop was asked for."""
    return _RCLPY_ERROR is None and rclpy.ok() and not _stop.is_set()


def spin():
    """Run every node's callbacks until :func:`shutdown`, SIGINT or SIGTERM."""
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            handlers[signum] = signal.signal(signum, lambda signum, frame: shutdown())
    try:
        while ok():
            _executor.spin_once(timeout_sec=MAX_WAIT_S)
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


def spin_once(node=None, timeout_s=MAX_WAIT_S):
    """Wait for work (at most ``timeout_s``) and run one ready callback of any node."""
    _executor.spin_once(timeout_sec=timeout_s)


def spin_until(node, predicate, timeout_s):
    """Spin until ``predicate()`` is true or ``timeout_s`` passed; return ``predicate()``."""
    end = time.monotonic() + timeout_s
    while not predicate() and ok():
        left = end - time.monotonic()
        if left <= 0:
            break
        spin_once(node, min(left, MAX_WAIT_S))
    return predicate()


def shutdown():
    """Ask :func:`spin` to return after the running callback (safe from any thread)."""
    _stop.set()
    if _executor is not None:
        _executor.wake()


def release_executor():
    """Shut the executor down while every node is alive (docs/middleware.md); idempotent."""
    global _executor
    _stop.set()
    executor, _executor = _executor, None
    if executor is not None:
        executor.shutdown(timeout_sec=1.0)


def try_shutdown():
    """Shut the executor and rclpy's context down; safe to call twice."""
    release_executor()
    if _RCLPY_ERROR is None:
        rclpy.try_shutdown()


def run(node_class, args=None):
    """Run a node until Ctrl-C, SIGTERM or :func:`shutdown`; SystemExit for a bad start."""
    try:
        init(args=args)
    except (RclpyMissing, ValueError) as err:  # no rclpy; a bad executor name
        try_shutdown()
        raise SystemExit(f'{node_class.__name__}: {err}') from None
    node = None
    try:
        node = node_class()
        node.check_parameters()
        node.started = True
        spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, CheckpointError) as err:
        raise SystemExit(f'{node_class.__name__}: {err}') from None
    finally:
        # Past the deadline: every thread's stack and status 1, from a thread without the GIL.
        faulthandler.dump_traceback_later(TEARDOWN_DEADLINE_S, exit=True)
        try:
            release_executor()
            if node is not None:
                node.destroy_node()
            try_shutdown()
        finally:
            faulthandler.cancel_dump_traceback_later()
