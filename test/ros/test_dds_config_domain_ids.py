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

"""Private domain ids: concurrent runs never share one, and a dead run's id is free again."""

import importlib
import os
import signal
import subprocess
import sys

from katana_sm.ros import dds_config
import pytest
from ros_support import child_env

HOLD = """
import sys
from katana_sm.ros import dds_config
ids = [dds_config.private_domain_id(int(k)) for k in sys.argv[1:]]
print(' '.join(map(str, ids)), flush=True)
sys.stdin.read()   # hold the reservations until the test closes stdin
"""


def holders(lock_dir, offsets_per_child):
    """Start one child per entry, each reserving its offsets; return them and their ids."""
    env = child_env(**{dds_config.DOMAIN_LOCK_DIR_ENV: lock_dir})
    children = [subprocess.Popen([sys.executable, '-c', HOLD, *map(str, offsets)], env=env,
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
                for offsets in offsets_per_child]
    ids = [[int(v) for v in child.stdout.readline().split()] for child in children]
    return children, ids


def release(children):
    for child in children:
        if child.poll() is None:
            child.stdin.close()
        child.wait(timeout=30)


def test_concurrent_runs_and_suites_never_share_a_domain_id(tmp_path):
    # Offsets 133 apart, and runs whose pids differ by a multiple of 133 (the number
    # of private ids), are where an id computed from pid + offset would collide.
    offsets = [[0, 133, 266], [0, 33, 50, 67], [0, 133], [1, 134]] + [[0]] * 8
    children, ids = holders(str(tmp_path), offsets)
    try:
        every = [i for per_child in ids for i in per_child]
        assert len(every) == sum(len(o) for o in offsets)
        assert len(set(every)) == len(every), ids
        assert all(i in dds_config.PRIVATE_DOMAIN_IDS for i in every)
    finally:
        release(children)


def test_one_offset_in_one_process_is_one_id_and_distinct_offsets_are_distinct(tmp_path):
    children, ids = holders(str(tmp_path), [[5, 5, 6, 5]])
    release(children)
    first, again, other, third = ids[0]
    assert first == again == third and other != first


def test_the_id_of_a_run_killed_with_sigkill_is_free_again(tmp_path):
    children, ids = holders(str(tmp_path), [[0]])
    held = ids[0][0]
    assert dds_config._try_reserve(str(tmp_path), held) is None   # taken while it runs
    children[0].send_signal(signal.SIGKILL)
    children[0].wait(timeout=30)
    fd = dds_config._try_reserve(str(tmp_path), held)
    assert fd is not None
    os.close(fd)


def test_when_every_id_is_held_the_error_says_so(tmp_path):
    size = len(dds_config.PRIVATE_DOMAIN_IDS)
    children, ids = holders(str(tmp_path), [range(size)])
    try:
        assert sorted(ids[0]) == list(dds_config.PRIVATE_DOMAIN_IDS)
        env = child_env(**{dds_config.DOMAIN_LOCK_DIR_ENV: str(tmp_path)})
        out = subprocess.run([sys.executable, '-c', HOLD, '0'], env=env, input='',
                             capture_output=True, text=True)
        assert out.returncode != 0 and 'every private domain id' in out.stderr, out.stderr
    finally:
        release(children)


def test_an_unusable_reservation_directory_is_refused_naming_the_variable(tmp_path):
    blocked = tmp_path / 'file'
    blocked.write_text('not a directory')
    env = child_env(**{dds_config.DOMAIN_LOCK_DIR_ENV: str(blocked / 'ids')})
    out = subprocess.run([sys.executable, '-c', HOLD, '0'], env=env, input='',
                         capture_output=True, text=True)
    assert out.returncode != 0
    assert dds_config.DOMAIN_LOCK_DIR_ENV in out.stderr, out.stderr


@pytest.mark.parametrize('suite', ['ros_support', 'nodes_support'])
def test_the_suites_own_ids_are_reserved_by_this_process(suite):
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, os.path.join(os.path.dirname(here), 'nodes'))
    try:
        domain = importlib.import_module(suite).TEST_DOMAIN_ID
    finally:
        sys.path.pop(0)
    assert dds_config._try_reserve(dds_config.domain_lock_dir(), domain) is None
