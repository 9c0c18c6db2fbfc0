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


"""The live recorder, as a process: what it reads of the task before it was there."""

import pytest
from test_malformed_messages import task_event

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(120)


def test_events_the_task_sent_before_the_recorder_matched_it_still_reach_it(
        start_node, probe, tmp_path):
    # The task's events are transient local (the last 1000): a recorder whose reader
    # matches the task's writer late (a loaded machine) reads them transient local too,
    # and so gets what was sent before, as a bag recorder does. The witness is one
    # malformed event sent before the recorder started, which it must warn about.
    events = probe.node.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                         '/experiment/events', depth=1000, latched=True)
    events.publish(task_event(probe, event='start', step='soon', tool='False', stops='8'))
    recorder = start_node('katana_sm.nodes.metrics_recorder',
                          parameters={'arms': ['/arm'], 'csv_path': str(tmp_path / 'm.csv')})
    found = recorder.wait_log(r"\[WARN\].*dropped a malformed event .*'step': 'soon'",
                              timeout_s=20.0)
    assert found, recorder.log()
    assert recorder.alive(), recorder.log()
