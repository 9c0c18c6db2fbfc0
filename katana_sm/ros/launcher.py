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
Start a node graph as child processes, and stop all of it.

Each node runs as ``python -m katana_sm.ros.launcher MODULE[:ENTRY] --ros-args ...`` in its
own process group, loopback only unless ``KATANA_SM_DDS_RANGE=subnet``
(:mod:`katana_sm.ros.dds_config`), and gets SIGTERM if the launcher dies (Linux). To stop,
the launcher sends SIGINT, then SIGTERM, then SIGKILL after each grace period. The launch
fails, naming each node, when one exited non-zero, died by a signal it was not sent, or
needed SIGKILL (docs/middleware.md).
"""

import ctypes
import dataclasses
import importlib
import os
import signal
import subprocess
import sys
import time

from katana_sm.ros import dds_config
import yaml

_PR_SET_PDEATHSIG = 1


@dataclasses.dataclass(frozen=True)
class NodeSpec:
    """
    One node of a graph.

    :param module: ``'katana_sm.nodes.arm_sim'`` (its ``main(args)``) or ``module:entry``
        as a console script names it.
    :param name: the ``__node`` remap; ``namespace``: e.g. ``'/dsm'`` (None: the defaults).
    :param params_files: params files in order; ``remaps``: ``(from, to)`` pairs;
        ``parameters``: ``(name, value)`` pairs given as ``-p`` (the last word).
    """

    module: str
    name: str = None
    namespace: str = None
    params_files: tuple = ()
    remaps: tuple = ()
    parameters: tuple = ()

    @property
    def executable(self):
        """The executable ``ros2 run`` knows it by (the entry point, or the module's)."""
        module, _, entry = self.module.partition(':')
        return entry or module.rpartition('.')[2]

    @property
    def label(self):
        return '/'.join(p for p in ((self.namespace or '').strip('/'),
                                    self.name or self.executable) if p)

    def ros_args(self):
        """Return the ``--ros-args ...`` list that configures this node."""
        args = ['--ros-args']
        if self.namespace:
            args += ['-r', f'__ns:={self.namespace}']
        if self.name:
            args += ['-r', f'__node:={self.name}']
        for path in self.params_files:
            args += ['--params-file', str(path)]
        for src, dst in self.remaps:
            args += ['-r', f'{src}:={dst}']
        for name, value in dict(self.parameters).items():
            args += ['-p', f'{name}:={_yaml_scalar(value)}']
        return args

    def command(self):
        return [sys.executable, '-m', 'katana_sm.ros.launcher', self.module] + self.ros_args()


def _yaml_scalar(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_yaml_scalar(v) for v in value) + ']'
    text = str(value)
    if isinstance(value, str):
        # rcl reads a -p value as YAML: '' would be no value at all, '0.5' a number.
        try:
            same = yaml.safe_load(text) == value
        except yaml.YAMLError:
            same = False
        if not same:
            return "'" + text.replace("'", "''") + "'"
    return text


def _signal_name(signum):
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f'signal {signum}'


def _die_with_parent():
    # In the child, before exec: SIGTERM when the launcher dies (Linux only).
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class Launcher:
    """
    A running graph of :class:`NodeSpec`: :meth:`start`, :meth:`shutdown`, or ``with``.

    :param env: extra environment for the children; ``grace_s``: each signal's grace.
    """

    def __init__(self, specs, env=None, grace_s=5.0, log=None):
        self.specs = list(specs)
        self.env = dds_config.process_environment(dict(os.environ, **(env or {})))
        self.grace_s = float(grace_s)
        self.log = log or sys.stderr
        self.processes = []
        self._sent = {}  # pid -> the last signal sent to stop it
        self._ended_early = set()  # pids that exited before the graph was stopped
        self._reported = set()  # pids whose exit was logged
        self._stopping = False

    def _say(self, text):
        print(f'[launcher] {text}', file=self.log, flush=True)

    def report_exits(self):
        """Log, once each, the nodes that have exited."""
        for spec, process in self.processes:
            if process.poll() is not None and process.pid not in self._reported:
                self._reported.add(process.pid)
                self._say(f'{spec.label} exited with {process.returncode}')

    def start(self):
        for spec in self.specs:
            process = subprocess.Popen(spec.command(), env=self.env, process_group=0,
                                       preexec_fn=_die_with_parent)
            self.processes.append((spec, process))
            self._say(f'started {spec.label} (pid {process.pid})')
        return self

    def pids(self):
        return [process.pid for _, process in self.processes]

    def alive(self):
        return [(spec, p) for spec, p in self.processes if p.poll() is None]

    def _signal_all(self, signum):
        for spec, process in self.alive():
            try:
                os.killpg(process.pid, signum)
                self._sent[process.pid] = signum
            except ProcessLookupError:
                pass

    def _wait_all(self, timeout_s):
        end = time.monotonic() + timeout_s
        while self.alive() and time.monotonic() < end:
            time.sleep(0.05)
        return not self.alive()

    def shutdown(self):
        """SIGINT every node, then SIGTERM, then SIGKILL; return when all are reaped."""
        if not self._stopping:
            self._stopping = True
            self._ended_early = {p.pid for _, p in self.processes if p.poll() is not None}
        for signum, wait_s in ((signal.SIGINT, self.grace_s), (signal.SIGTERM, self.grace_s),
                               (signal.SIGKILL, self.grace_s)):
            if not self.alive():
                break
            if signum != signal.SIGINT:
                self._say(f'{len(self.alive())} node(s) still running: '
                          f'{signal.Signals(signum).name}')
            self._signal_all(signum)
            self._wait_all(wait_s)
        for _, process in self.processes:
            process.wait()
        self.report_exits()
        failed = self.failures()
        if failed:
            self._say('failed: ' + '; '.join(f'{label} {why}' for label, why in failed))

    def failures(self):
        """Return ``[(label, why)]`` of the nodes that failed (see the module), in start order."""
        out = []
        for spec, process in self.processes:
            code = process.poll()
            if code is None or code == 0:
                continue
            if code > 0:
                out.append((spec.label, f'exited with status {code}'))
                continue
            name = _signal_name(-code)
            if process.pid in self._ended_early or self._sent.get(process.pid) != -code:
                out.append((spec.label, f'died by {name}'))
            elif -code == signal.SIGKILL:
                out.append((spec.label, 'was killed with SIGKILL: it ignored SIGINT and '
                                        'SIGTERM'))
        return out

    def exit_code(self):
        """Return 0, or the first failed node's status (128 + signal, as a shell says)."""
        for spec, process in self.processes:
            if spec.label in dict(self.failures()):
                code = process.returncode
                return code if code > 0 else 128 - code
        return 0

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.shutdown()


def run_graph(specs, env=None, until='katana_sm.nodes.reaching_task', timeout_s=None,
              grace_s=5.0, log=None):
    """
    Start a graph; wait until the node ``until`` exits, or all have, or Ctrl-C/SIGTERM; stop all.

    :return: the launcher's exit code if a node failed, else that of ``until`` (None if
        it was stopped from outside, or ``until`` is None).
    """
    launcher = Launcher(specs, env=env, grace_s=grace_s, log=log)
    stop = {'now': False}

    def on_signal(signum, frame):
        stop['now'] = True

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    launcher.start()
    watched = [p for s, p in launcher.processes if s.module == until]
    started = time.monotonic()
    try:
        while not stop['now'] and launcher.alive():
            launcher.report_exits()
            if watched and watched[0].poll() is not None:
                break
            if timeout_s is not None and time.monotonic() - started > timeout_s:
                break
            time.sleep(0.05)
    finally:
        launcher.shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if launcher.failures():
        return launcher.exit_code()
    return watched[0].returncode if watched else None


def _child_main(argv):
    """``python -m katana_sm.ros.launcher MODULE[:ENTRY] ...``: ``MODULE.main`` (or ENTRY)."""
    if not argv:
        print('usage: python -m katana_sm.ros.launcher MODULE[:ENTRY] [--ros-args ...]',
              file=sys.stderr)
        return 2
    name, _, entry = argv[0].partition(':')
    module = importlib.import_module(name)
    return getattr(module, entry or 'main')(argv)


if __name__ == '__main__':
    sys.exit(_child_main(sys.argv[1:]))
