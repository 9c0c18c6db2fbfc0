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
test/ mirrors the package: the tests of ``katana_sm/<folder>/<module>.py`` are in
``test/<folder>/test_<module>.py`` (or ``test_<module>_<aspect>.py``).

``test/nodes`` and ``test/integration`` are the exceptions by design: a node's behaviour
(a watchdog, a restart, malformed input) is tested across the nodes, and a graph across
them all. The folders have no ``__init__.py``, so two test files may not share a name.
"""

import collections
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.join(os.path.dirname(HERE), 'katana_sm')
MIRRORED = ('core', 'experiments', 'ros', 'sim', 'vision')


def _test_files(folder):
    return sorted(f for f in os.listdir(os.path.join(HERE, folder))
                  if f.startswith('test_') and f.endswith('.py'))


def module_tested(folder, name):
    """Return the module of ``katana_sm/<folder>`` that ``test_<name>.py`` is named after."""
    parts = name[len('test_'):-len('.py')].split('_')
    for n in range(len(parts), 0, -1):
        stem = '_'.join(parts[:n])
        base = os.path.join(PACKAGE, folder, stem)
        if os.path.isfile(base + '.py') or os.path.isdir(base):
            return stem
    return None


@pytest.mark.parametrize('folder', MIRRORED)
def test_each_test_file_is_named_after_a_module_of_its_folder(folder):
    strays = [f for f in _test_files(folder) if module_tested(folder, f) is None]
    assert not strays, f'test/{folder}: no katana_sm/{folder} module named by {strays}'


def test_no_two_test_files_share_a_name():
    seen = collections.defaultdict(list)
    for root, dirs, files in os.walk(HERE):
        dirs[:] = [d for d in dirs if d not in ('fake_launch', '__pycache__')]
        for f in files:
            if f.endswith('.py') and f != 'conftest.py':  # pytest keeps conftests apart
                seen[f].append(os.path.relpath(os.path.join(root, f), HERE))
    shared = {name: where for name, where in seen.items() if len(where) > 1}
    assert not shared, shared


def test_the_rule_finds_a_module_by_its_longest_name():
    assert module_tested('core', 'test_katana_stack.py') == 'katana_stack'
    assert module_tested('core', 'test_katana_published_chain.py') == 'katana'
    assert module_tested('core', 'test_strategies.py') == 'strategies'
    assert module_tested('core', 'test_nothing_here.py') is None
