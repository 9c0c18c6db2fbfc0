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

"""set_thread_priority: range checked, applied to every thread, undone with 0."""

import os
import subprocess
import sys

from katana_sm.ros.realtime import set_thread_priority
from node_harness import no_rtprio, unprivileged_prefix
import pytest


@pytest.mark.parametrize('priority', [-1, 100])
def test_a_priority_out_of_range_is_refused_naming_the_parameter(priority):
    with pytest.raises(ValueError, match='thread_priority'):
        set_thread_priority(priority)


#: In a child process with an extra thread, so that this one is not touched.
CHILD = """
import os, sys, threading
from katana_sm.ros.realtime import set_thread_priority
stop = threading.Event()
worker = threading.Thread(target=stop.wait)
worker.start()
why_not = set_thread_priority(7)
if why_not:
    print('refused:', why_not)
    stop.set()
    sys.exit(3)
tids = [int(t) for t in os.listdir('/proc/self/task')]
assert len(tids) >= 2
assert all(os.sched_getscheduler(t) == os.SCHED_FIFO for t in tids)
assert all(os.sched_getparam(t).sched_priority == 7 for t in tids)
later = threading.Thread(target=lambda: print('later', os.sched_getscheduler(0)))
later.start()
later.join()
assert set_thread_priority(0) is None
assert all(os.sched_getscheduler(t) == os.SCHED_OTHER for t in tids)
stop.set()
"""


def test_every_thread_gets_the_priority_and_zero_restores_the_normal_policy():
    result = subprocess.run([sys.executable, '-c', CHILD], capture_output=True, text=True)
    if result.returncode == 3:
        pytest.skip('SCHED_FIFO is not allowed to this process, so the privileged path '
                    f'cannot run here: {result.stdout.strip()}')
    assert result.returncode == 0, result.stderr
    assert f'later {os.SCHED_FIFO}' in result.stdout


def test_without_the_privilege_the_priority_is_refused_saying_what_is_missing():
    try:
        prefix = unprivileged_prefix()
    except RuntimeError as err:
        pytest.skip(f'cannot take the real-time privilege away here: {err}')
    result = subprocess.run(prefix + [sys.executable, '-c', CHILD], capture_output=True,
                            text=True, preexec_fn=no_rtprio)
    assert result.returncode == 3, (result.stdout, result.stderr)
    assert 'could not set SCHED_FIFO priority 7' in result.stdout
    assert 'CAP_SYS_NICE' in result.stdout
