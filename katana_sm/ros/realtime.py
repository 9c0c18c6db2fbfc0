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
Real-time scheduling for a control process, as ros2_control's ``thread_priority``.

``SCHED_FIFO`` for every thread of the process (the middleware's receive threads too;
later threads inherit it). It needs ``CAP_SYS_NICE`` or an ``rtprio`` limit; without it
the process keeps its normal scheduling (docs/graph.md).
"""

import os


def set_thread_priority(priority):
    """Put every thread under ``SCHED_FIFO`` at 1-99 (0: ``SCHED_OTHER``); None, or why not."""
    priority = int(priority)
    if not 0 <= priority <= 99:
        raise ValueError(f'thread_priority must be in [0, 99], got {priority}')
    if not hasattr(os, 'sched_setscheduler') or not os.path.isdir('/proc/self/task'):
        return 'real-time scheduling needs Linux'
    policy = os.SCHED_FIFO if priority else os.SCHED_OTHER
    failed = []
    for tid in sorted(int(t) for t in os.listdir('/proc/self/task')):
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
        except ProcessLookupError:
            continue  # the thread ended meanwhile
        except OSError as err:
            failed.append(f'thread {tid}: {err.strerror}')
    if failed:
        return ('could not set SCHED_FIFO priority %d (%s); it needs CAP_SYS_NICE or an '
                'rtprio limit' % (priority, '; '.join(failed[:2])))
    return None
