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
The reaching task with ``targets: ball`` (the hardware graph's ``targets:=ball``).

The probe plays the arm (its joint states), its controller (the phase it reports on
``metrics``) and the camera tracker (the ball on ``/target_position``). While the
ball is seen, each stop is the ball's position; once it is gone for longer than
``ball_timeout_s``, the stops are skipped with a warning and the protocol goes on.
"""

import re
import time

from nodes_support import diagnostics, play_arm, point
import pytest

pytestmark = pytest.mark.timeout(120)

BALL = (0.31, -0.12, 0.27)
PARAMETERS = {'mode': 'realtime', 'rate_hz': 50.0, 'targets': 'ball', 'arms': ['/arm'],
              'steps': 50, 'eval.every': 50, 'eval.iterations': 20, 'eval.stops': 2,
              'tool.at_step': 100000, 'exit_when_done': True, 'start_delay_s': 0.5,
              'ball_timeout_s': 0.3}


def test_the_stops_are_the_balls_while_it_is_seen_and_skipped_when_it_is_not(
        start_node, probe):
    events = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/experiment/events',
                          depth=1000)
    phases = probe.listen('std_msgs/msg/String', '/experiment/phase')
    states = probe.publisher('sensor_msgs/msg/JointState', '/arm/joint_states')
    metrics = probe.publisher('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
    ball = probe.publisher('geometry_msgs/msg/PointStamped', '/target_position')
    task = start_node('katana_sm.nodes.reaching_task', parameters=PARAMETERS)
    assert probe.wait_matched(states) and probe.wait_matched(ball), task.log()

    def said():
        return [diagnostics(m)['reaching_task'] for _, m in events]

    def play():
        play_arm(probe, states, metrics, phases)
        # The tracker sees the ball until the first evaluation ends.
        if not any(e['event'] == 'end' for e in said()):
            ball.publish(point(probe, BALL))

    deadline = time.monotonic() + 90.0
    while task.alive() and time.monotonic() < deadline:
        probe.spin_for(0.2, 0.02, play)
    assert task.wait(timeout_s=10.0) == 0, task.log()
    done = said()
    starts = [i for i, e in enumerate(done) if e['event'] == 'start']
    assert len(starts) == 2, done
    first = [e for e in done[starts[0]:starts[1]] if e['event'] == 'stop']
    second = [e for e in done[starts[1]:] if e['event'] == 'stop']
    assert len(first) == 2, done
    for stop in first:
        assert tuple(float(stop[k]) for k in 'xyz') == BALL, stop
    assert second == [], second
    assert re.search(r'evaluation at step 50: a stop at iteration \d+ skipped: the ball was '
                     r'last seen \d+\.\d+ s ago \(ball_timeout_s 0\.3\)', task.log()), task.log()
    assert 'protocol done' in task.log()
