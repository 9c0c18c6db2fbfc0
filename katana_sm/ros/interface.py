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
The node interface: what a node module uses, the same on rclpy and on Cyclone DDS.

A node is a :class:`Node` subclass whose ``__init__`` declares its parameters, reads
them once, and builds publishers, subscriptions and timers; its module ends with::

    def main(args=None):
        run(MyNode, args)

The backend is chosen once per process, at the first use: rclpy if it can be imported,
else Cyclone DDS; ``KATANA_SM_BACKEND=rclpy`` or ``=dds`` forces one.
"""

import faulthandler
import importlib
import os
import sys
import time

from katana_sm.core.checkpoint import CheckpointError
from katana_sm.core.config import ConfigError
from katana_sm.ros import params

BACKEND_ENV = 'KATANA_SM_BACKEND'
#: The longest a node's way out (its stop command, its checkpoint, the middleware's
#: teardown) may take before the process reports the stacks and exits with status 1.
TEARDOWN_DEADLINE_S = 30.0
_BACKENDS = {'rclpy': 'katana_sm.ros.backend_rclpy', 'dds': 'katana_sm.ros.backend_dds'}

_selected = None


class BackendError(RuntimeError):
    """The requested middleware backend cannot be used; the message says why."""


def _rclpy_importable():
    try:
        importlib.import_module('rclpy')
    except ImportError:
        return False
    return True


def preferred_backend():
    """
    Return the name of the backend a process started now would choose, choosing none.

    :return: ``KATANA_SM_BACKEND`` if set, else ``'rclpy'`` if importable, else ``'dds'``.
    """
    wanted = os.environ.get(BACKEND_ENV, '').strip().lower()
    if wanted:
        return wanted
    return 'rclpy' if _rclpy_importable() else 'dds'


def select_backend(name=None):
    """
    Return the backend module, choosing it on the first call.

    :param name: ``'rclpy'`` or ``'dds'``; default: ``KATANA_SM_BACKEND``, else rclpy if
        importable, else dds.
    :raises BackendError: for an unknown name, for rclpy when it cannot be imported, or
        for a different choice while the one made is initialised.
    """
    global _selected
    wanted = name or os.environ.get(BACKEND_ENV, '').strip().lower() or None
    if wanted is not None and wanted not in _BACKENDS:
        raise BackendError(f"{BACKEND_ENV}={wanted!r}: expected 'rclpy' or 'dds'")
    if _selected is not None:
        if wanted is None or wanted == _selected.NAME:
            return _selected
        if _selected.ok():
            raise BackendError(f'backend {_selected.NAME!r} is already in use in this '
                               f'process; cannot switch to {wanted!r}')
    if wanted is None:
        wanted = 'rclpy' if _rclpy_importable() else 'dds'
    try:
        _selected = importlib.import_module(_BACKENDS[wanted])
    except ImportError as err:
        hint = ("pip install 'katana_sm[ros]' (CPython 3.10-3.13 on Linux x86_64) or "
                'source /opt/ros/jazzy/setup.bash' if wanted == 'rclpy'
                else "pip install 'katana_sm[dds]' (cyclonedds)")
        raise BackendError(f'backend {wanted!r} cannot be imported ({err}); {hint}') from None
    return _selected


def backend_name():
    """Return ``'rclpy'`` or ``'dds'``, choosing the backend if not done yet."""
    return select_backend().NAME


def message_type(name):
    """
    Return the backend's class for a ROS message type.

    :param name: ``'sensor_msgs/msg/JointState'`` (or ``'sensor_msgs/JointState'``).
    :return: rclpy's generated class under rclpy, the IDL class under DDS.
    """
    return select_backend().message_type(name)


class Logger:
    """
    A node's logger: ``debug``, ``info``, ``warning``, ``error``, ``fatal``.

    Each takes ``throttle_duration_sec`` (at most one message per call site per that
    many seconds) and ``once`` (only the first time this call site is hit), as rclpy's
    do, and returns whether the message was emitted. ``throttle_key`` splits a call
    site's throttle further (one per input a node drops messages of, so that a bad
    stream does not silence the warnings about another).
    """

    def __init__(self, emit):
        self._emit = emit
        self._last = {}

    def _log(self, level, text, throttle_duration_sec, once, throttle_key):
        if throttle_duration_sec or once:
            caller = sys._getframe(2)
            site = (caller.f_code.co_filename, caller.f_lineno, throttle_key)
            now = time.monotonic()
            last = self._last.get(site)
            if last is not None and (once or now - last < throttle_duration_sec):
                return False
            self._last[site] = now
        self._emit(level, str(text))
        return True

    def debug(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log('debug', text, throttle_duration_sec, once, throttle_key)

    def info(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log('info', text, throttle_duration_sec, once, throttle_key)

    def warning(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log('warning', text, throttle_duration_sec, once, throttle_key)

    def error(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log('error', text, throttle_duration_sec, once, throttle_key)

    def fatal(self, text, throttle_duration_sec=None, once=False, throttle_key=None):
        return self._log('fatal', text, throttle_duration_sec, once, throttle_key)


class Node:
    """
    Base class of every katana_sm node; the backend is hidden behind it.

    :param node_name: the default name (``-r __node:=other`` renames it).
    """

    def __init__(self, node_name):
        self.backend = select_backend()
        self.impl = self.backend.create_node(node_name)
        self._parameters = params.ParameterTable(self.impl.overrides,
                                                 self.impl.builtin_parameters)
        self.logger = Logger(self.impl.log)
        self._destroyed = False
        #: True once :func:`run` has built the node and checked its parameters: a node
        #: that did not start must not write anything (a checkpoint, results) on its way out.
        self.started = False

    @property
    def name(self):
        return self.impl.name

    @property
    def namespace(self):
        return self.impl.namespace

    @property
    def fully_qualified_name(self):
        return self.impl.fully_qualified_name

    # -- parameters --------------------------------------------------------------------

    def declare_parameter(self, name, default):
        """
        Declare a parameter; return its value (from params files / ``-p``, else default).

        :param default: bool, int, float, str or a list of one of those; fixes the type.
        :raises ConfigError: naming ``name`` for an override of the wrong type.
        """
        value = self._parameters.declare(name, default)
        if value != []:  # an empty list has no ROS parameter type to declare
            self.impl.declare_parameter(name, value)
        return value

    def declare_parameters(self, defaults):
        """Declare every ``{name: default}``; return ``{name: value}``."""
        return {name: self.declare_parameter(name, default)
                for name, default in defaults.items()}

    def declare_config(self, config, prefix=''):
        """
        Declare every field of a config dataclass; return it with the overrides applied.

        ``declare_config(DSMConfig(), 'dsm.')`` declares ``dsm.vigilance`` etc. with the
        dataclass's defaults; the result is validated by the dataclass itself.

        :raises ConfigError: naming the full key for a wrong type or a bad value.
        """
        values = {name: self.declare_parameter(name, default)
                  for name, default in params.flat_defaults(config, prefix).items()}
        return params.apply_values(config, values, prefix)

    def get_parameter(self, name):
        """Return the value of a declared parameter."""
        try:
            return self._parameters.values[name]
        except KeyError:
            raise ConfigError(name, 'not declared') from None

    def check_parameters(self):
        """Raise :class:`ConfigError` for an override no declaration claimed (run() calls it)."""
        self._parameters.check_unknown()

    # -- topics and timers -------------------------------------------------------------

    def message_type(self, name):
        """Return the backend's class for ``name`` (see :func:`message_type`)."""
        return self.backend.message_type(name)

    def _msg_class(self, msg_type):
        return self.backend.message_type(msg_type) if isinstance(msg_type, str) else msg_type

    def create_publisher(self, msg_type, topic, depth=10, reliable=True):
        """
        Return a publisher (``.publish(msg)``) on ``topic``.

        :param msg_type: a class from :func:`message_type` or a type name.
        :param topic: relative (gets the namespace), absolute, or private (``~/x``).
        :param depth: keep-last history depth.
        :param reliable: reliable (rclpy's default QoS) or best effort (sensor data).
        """
        return self.impl.create_publisher(self._msg_class(msg_type), topic, depth, reliable)

    def create_subscription(self, msg_type, topic, callback, depth=10, reliable=True):
        """Subscribe ``callback(msg)`` to ``topic`` (arguments as :meth:`create_publisher`)."""
        return self.impl.create_subscription(self._msg_class(msg_type), topic, callback,
                                             depth, reliable)

    def create_timer(self, period_s, callback):
        """Call ``callback()`` every ``period_s`` seconds; the result has ``cancel()``."""
        return self.impl.create_timer(period_s, callback)

    # -- time --------------------------------------------------------------------------

    def now(self):
        """Return the current time as the backend's ``builtin_interfaces/msg/Time``."""
        return self.impl.now()

    def now_s(self):
        """Return the current time in seconds (float)."""
        return self.impl.now_ns() * 1e-9

    def destroy_node(self):
        """Release the node; a subclass may extend it (e.g. to save a checkpoint)."""
        if not self._destroyed:
            self._destroyed = True
            self.impl.destroy()


def run(node_class, args=None):
    """
    Run a node until Ctrl-C, SIGTERM or :func:`shutdown`; what each ``main`` calls.

    :param node_class: a :class:`Node` subclass constructed without arguments.
    :param args: the command line (``sys.argv`` when None).
    :raises SystemExit: with the message, for a bad parameter (the key is named).
    """
    backend = select_backend()
    backend.init(args=args)
    node = None
    try:
        node = node_class()
        node.check_parameters()
        node.started = True
        backend.spin(node.impl)
    except (KeyboardInterrupt, backend.ExternalShutdownException):
        pass
    except (ConfigError, CheckpointError) as err:
        # A bad parameter or checkpoint stops the node at start with one clear line.
        raise SystemExit(f'{node_class.__name__}: {err}') from None
    finally:
        # A way out that hangs must not hang for ever (a ``ros2 run`` in a terminal has
        # no launcher to kill it): past the deadline the interpreter prints every
        # thread's stack and exits with status 1, from a thread that needs no GIL.
        faulthandler.dump_traceback_later(TEARDOWN_DEADLINE_S, exit=True)
        try:
            # Executor first, nodes second: see backend_rclpy.release_executor.
            backend.release_executor()
            if node is not None:
                node.destroy_node()
            backend.try_shutdown()
        finally:
            faulthandler.cancel_dump_traceback_later()


def spin_once(node, timeout_s=0.1):
    """Run the callbacks that are ready, waiting at most ``timeout_s`` (tests, tools)."""
    node.backend.spin_once(node.impl, timeout_s=timeout_s)


def spin_until(node, predicate, timeout_s):
    """Spin until ``predicate()`` is true or ``timeout_s`` passed; return ``predicate()``."""
    end = time.monotonic() + timeout_s
    while not predicate() and node.backend.ok():
        left = end - time.monotonic()
        if left <= 0:
            break
        spin_once(node, min(left, 0.1))
    return predicate()


def init(args=None):
    """Initialise the backend without running a node (tests, tools); pair with :func:`shutdown`."""
    select_backend().init(args=args)


def shutdown():
    """Ask the running node to stop (from a callback or another thread)."""
    select_backend().shutdown()


def try_shutdown():
    """Shut the backend down; safe to call twice."""
    select_backend().try_shutdown()
