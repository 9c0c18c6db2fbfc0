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
The reaching task's ``wait_for_nodes``: no evaluation starts before a named node listens.

The probe plays the arm (its joint states) and its controller (the phase on
``metrics``). The task is told to wait for ``late_recorder``, which appears only after
a few seconds, as a bag recorder that discovers the graph late does: until it
subscribes to the events and to the arm's metrics, the task announces nothing and says
whom it waits for; then the late node hears the first evaluation from its start.
"""

import re
import time

from katana_sm.ros import interface
from nodes_support import diagnostics, play_arm
import pytest

pytestmark = pytest.mark.timeout(120)

PARAMETERS = {'mode': 'realtime', 'rate_hz': 50.0, 'arms': ['/arm'], 'steps': 10,
              'eval.every': 10, 'eval.iterations': 10, 'eval.stops': 2,
              'tool.at_step': 100000, 'exit_when_done': True, 'start_delay_s': 0.2,
              'stall_warning_s': 0.5, 'wait_for_nodes': ['late_recorder']}


def test_no_evaluation_starts_before_the_named_node_subscribes(start_node, probe):
    events = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/experiment/events',
                          depth=1000)
    phases = probe.listen('std_msgs/msg/String', '/experiment/phase')
    states = probe.publisher('sensor_msgs/msg/JointState', '/arm/joint_states')
    metrics = probe.publisher('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    task = start_node('katana_sm.nodes.reaching_task', parameters=PARAMETERS)
    assert probe.wait_matched(states), task.log()

    def play():
        play_arm(probe, states, metrics, phases)

    probe.spin_for(4.0, 0.02, play)
    assert events == [] and phases == [], 'the task started without late_recorder'
    assert task.wait_log(re.escape("waiting for ['late_recorder'] (start)"), 10.0), task.log()

    late = interface.Node('late_recorder')
    heard = []
    late.create_subscription('diagnostic_msgs/msg/DiagnosticArray', '/experiment/events',
                             lambda m: heard.append(diagnostics(m)['reaching_task']),
                             depth=1000)
    late.create_subscription('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics',
                             lambda m: None)
    try:
        deadline = time.monotonic() + 60.0
        while task.alive() and time.monotonic() < deadline:
            probe.spin_for(0.2, 0.02, play)
        assert task.wait(timeout_s=10.0) == 0, task.log()
        assert [e['event'] for e in heard][:1] == ['start'], heard
        assert heard[0]['step'] == '0', heard[0]
        assert sum(e['event'] == 'stop' for e in heard) == 2 * 2, heard
    finally:
        late.destroy_node()
