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
Shared fixtures (small bodies with known kinematics), and the tests that need rclpy.

A test of the node graph is marked ``rclpy`` (every test under ``test/nodes`` and
``test/integration`` is, by its directory). Where rclpy cannot be imported, those tests
are skipped with the reason, the session's header says so and its summary counts them:
they never pass there without having run.
"""

import os

from katana_sm.core.body import Body
from katana_sm.core.space import SensorimotorSpace
from katana_sm.ros.interface import rclpy_missing
import numpy as np
import pytest

RCLPY_MISSING = rclpy_missing()
_HERE = os.path.dirname(os.path.abspath(__file__))  # test/
_GRAPH_DIRS = tuple(os.path.join(_HERE, name) + os.sep
                    for name in ('nodes', 'integration'))


#: Where the slowest files are (process graphs, sweeps on process pools and Dask), in
#: the order they run: first, so that ``make test``'s workers (pytest-xdist, one file per
#: worker at a time) do not end with one of them alone on a long file.
_SLOW_FIRST = ('integration', 'nodes', 'test_loopback_only.py', 'experiments',
               'test_profiles.py')


def _slow_first(item):
    top = os.path.relpath(str(item.path), _HERE)
    top = top.split(os.sep)[0]
    return _SLOW_FIRST.index(top) if top in _SLOW_FIRST else len(_SLOW_FIRST)


#: The tests that start node processes or speak DDS: their deadlines and bounds are timed
#: in real time, so ``make test`` runs them (marked ``realtime``) in one process at the
#: normal priority, with the others niced beside them.
_PROCESS_TESTS = tuple(os.path.join(_HERE, name)
                       for name in ('nodes' + os.sep, 'integration' + os.sep, 'ros' + os.sep,
                                    'sim' + os.sep, 'vision' + os.sep, 'test_loopback_only.py'))


#: The files that run a whole graph (a dozen node processes for half a minute, a core's
#: worth of CPU): ``make test`` runs the tests of processes and DDS on two workers, and
#: these all on one of them (their ``xdist_group``), one after the other, so that no graph
#: ever shares the machine with another.
_GRAPH_FILES = tuple(os.path.join(_HERE, *name.split('/'))
                     for name in ('integration/test_graph_learning.py',
                                  'integration/test_graph_best.py',
                                  'integration/test_bag_graph.py',
                                  'nodes/test_hardware_graph.py',
                                  'nodes/test_paper_graph_stack.py',
                                  'nodes/test_tracker_node.py',
                                  'test_loopback_only.py'))


#: The real-time graph, whose step-0 numbers left their bounds twice with a test at the
#: normal priority beside it (RL 796 mm beside another graph, 729 mm beside the other
#: worker's tests; at most 627 allowed): marked ``alone``, ``make test`` runs it after the
#: two workers, in one process, with only the niced run beside it (docs/testing.md).
_ALONE_FILES = tuple(os.path.join(_HERE, *name.split('/'))
                     for name in ('integration/test_graph_realtime.py',))


def _xdist_group(item):
    # One group per file (a file's module fixtures start its processes once), and one for
    # every graph file together.
    path = str(item.path)
    if path.startswith(_GRAPH_FILES):
        return 'graphs'
    return os.path.relpath(path, _HERE)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    # Stable: each file's tests keep their order. The graph files first, so that their
    # group (scheduled where its first test is) starts at once on a worker of its own.
    items.sort(key=lambda item: (_slow_first(item), not str(item.path).startswith(_GRAPH_FILES)))
    for item in items:
        if str(item.path).startswith(_GRAPH_DIRS):
            item.add_marker(pytest.mark.rclpy)
        if str(item.path).startswith(_PROCESS_TESTS):
            item.add_marker(pytest.mark.realtime)
        if str(item.path).startswith(_ALONE_FILES):
            item.add_marker(pytest.mark.alone)
        item.add_marker(pytest.mark.xdist_group(_xdist_group(item)))
    if RCLPY_MISSING is None:
        return
    skip = pytest.mark.skip(reason=f'needs rclpy: {RCLPY_MISSING}')
    for item in items:
        if item.get_closest_marker('rclpy') is not None:
            item.add_marker(skip)


def pytest_report_header(config):
    if RCLPY_MISSING is None:
        import rclpy
        return f'rclpy: {os.path.dirname(rclpy.__file__)}'
    return f'rclpy: MISSING, the tests of the node graph are skipped: {RCLPY_MISSING}'


def pytest_terminal_summary(terminalreporter):
    if RCLPY_MISSING is None:
        return
    skipped = [r for r in terminalreporter.stats.get('skipped', ())
               if 'needs rclpy' in str(getattr(r, 'longrepr', ''))]
    terminalreporter.write_line(f'{len(skipped)} tests of the node graph did not run: '
                                f'rclpy is missing ({RCLPY_MISSING})', yellow=True)


class LinearBody(Body):
    """A 2-joint body whose hand is ``x = A theta`` (a constant Jacobian)."""

    def __init__(self, matrix=((1.0, 0.5), (-0.3, 1.0)), step=0.01):
        self.matrix = np.asarray(matrix, dtype=float)
        super().__init__(SensorimotorSpace((-1.0, -1.0), (1.0, 1.0), (-2.0, -2.0), (2.0, 2.0),
                                           step, ('j1', 'j2')))

    def forward(self, theta):
        return np.asarray(theta, dtype=float) @ self.matrix.T

    def jacobian(self, theta):
        return np.broadcast_to(self.matrix, np.shape(theta)[:-1] + self.matrix.shape)


@pytest.fixture
def linear_body():
    return LinearBody()
