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
A controller is safe by itself, in front of an arm that is not.

The arm is ``arm_sim`` with ``emulate: forward_controller``: like a real Katana behind
ros2_control's forward command controllers it holds the last command, clamps nothing
and has no watchdog. Against it the controller is pushed into the joint limits,
signalled mid-move, made to raise in its step, starved of its inputs and given absurd
parameters: no joint goes past a limit or over its speed limit, and the arm is told
to stop. Stop latencies are measured on this process's clock (receive times) and
printed; the bounds asserted are behaviour (a stop came, after the cause) with room
for a loaded machine; the rule itself (timeout plus one period) is proven on a fake
clock in ``test/core/test_controller.py``.
"""

import os
import signal
import time

from katana_sm.core.katana import JOINT_HIGH, JOINT_LOW, SPEED_LIMITS_RAD_S
from nodes_support import diagnostics, float_array
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(240)

RATE_HZ = 50.0
PERIOD_S = 1.0 / RATE_HZ
#: The controller's default input timeout: ten periods.
TIMEOUT_S = 10 * PERIOD_S
#: How long a stale-input test waits for the stop: room for a loaded machine. The
#: rule's timing (timeout plus one period) is proven on a fake clock.
STOP_WAIT_S = 5.0
HIGH, LOW = np.array(JOINT_HIGH), np.array(JOINT_LOW)
NEAR_HIGH = (HIGH - 0.04).tolist()
MID = (0.5 * (HIGH + LOW)).tolist()
TOPICS = {'velocity': ('std_msgs/msg/Float64MultiArray',
                       '/arm/forward_velocity_controller/commands'),
          'position': ('std_msgs/msg/Float64MultiArray',
                       '/arm/forward_position_controller/commands'),
          'trajectory': ('trajectory_msgs/msg/JointTrajectory',
                         '/arm/joint_trajectory_controller/joint_trajectory')}


class Rig:
    """An emulated forward-controller arm, a DSM controller, and the probe that drives them."""

    def __init__(self, start_node, probe, interface='velocity', initial=NEAR_HIGH,
                 module='katana_sm.nodes.controller:dsm_controller', controller=None, env=None,
                 start_controller=True):
        self.probe = probe
        self.interface = interface
        self.arm = start_node('katana_sm.nodes.arm_sim', namespace='/arm', parameters={
            'mode': 'realtime', 'rate_hz': RATE_HZ, 'emulate': 'forward_controller',
            'initial_positions': list(initial)})
        self.states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states',
                                   depth=1000)
        self.diags = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/diagnostics')
        self.commands = probe.listen(*TOPICS[interface], depth=1000)
        self.metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/metrics')
        self.phase = probe.publisher('std_msgs/msg/String', '/experiment/phase')
        self.babble = probe.publisher('std_msgs/msg/Float64MultiArray', '/arm/babble_commands')
        params = dict({'mode': 'realtime', 'controller.rate_hz': RATE_HZ,
                       'controller.interface': interface, 'metrics_period_s': 0.2},
                      **(controller or {}))
        self.ctrl = (start_node(module, namespace='/arm', parameters=params, env=env)
                     if start_controller else None)

    def start_babbling(self):
        assert self.probe.spin_until(lambda: self.states and self.metrics, 60.0), \
            self.arm.log() + self.ctrl.log()
        self.probe.publish_matched(self.phase,
                                   self.probe.message('std_msgs/msg/String', data='babble'),
                                   count=2)

    def babble_for(self, seconds, command=(1.0, 1.0, 1.0, 1.0)):
        self.probe.spin_for(seconds, PERIOD_S, lambda: self.babble.publish(
            float_array(self.probe, command)))

    def babble_until(self, predicate, timeout_s, command=(1.0, 1.0, 1.0, 1.0)):
        """Babble, one command a period, until ``predicate()`` holds; return it."""
        end = time.monotonic() + timeout_s
        while not predicate() and time.monotonic() < end:
            self.babble_for(PERIOD_S, command)
        return predicate()

    def sent(self, since=0):
        """Return ``[(receive time, values)]`` of the commands seen (goals for positions)."""
        out = []
        for t, msg in self.commands[since:]:
            values = msg.points[0].positions if self.interface == 'trajectory' else msg.data
            out.append((t, np.array(list(values), dtype=float)))
        return out

    def positions(self, since=0):
        return np.array([list(m.position) for _, m in self.states[since:]])

    def arm_diagnostics(self):
        assert self.probe.spin_until(lambda: self.diags, 10.0)
        return diagnostics(self.diags[-1][1])['arm_sim']

    def moving(self):
        return self.sent() and np.any(self.sent()[-1][1] != 0.0)


def assert_never_past_a_limit(rig):
    positions = rig.positions()
    assert np.all(positions <= HIGH + 1e-9), positions.max(axis=0) - HIGH
    assert np.all(positions >= LOW - 1e-9), LOW - positions.min(axis=0)
    diag = rig.arm_diagnostics()
    assert float(diag['beyond_limits_rad']) <= 1e-9, diag
    assert float(diag['speed_ratio']) <= 1.0 + 1e-9, diag


@pytest.mark.parametrize('interface', ['velocity', 'position', 'trajectory'])
def test_pushed_into_its_limits_the_arm_gets_there_and_no_further(
        start_node, probe, interface):
    rig = Rig(start_node, probe, interface)
    rig.start_babbling()
    rig.babble_for(3.0)
    sent = rig.sent()
    assert len(sent) > 50, rig.ctrl.log()
    assert_never_past_a_limit(rig)
    # It did drive the joints to their limits: within a step of each.
    assert np.all(rig.positions()[-1] >= HIGH - 0.01), rig.positions()[-1] - HIGH
    if interface == 'velocity':
        speeds = np.abs(np.array([v for _, v in sent]))
        assert np.all(speeds <= np.array(SPEED_LIMITS_RAD_S) + 1e-12)
        # At the end every joint sits at its limit and is not pushed any more.
        assert np.all(sent[-1][1] <= 1e-9), sent[-1][1]
    else:
        goals = np.array([v for _, v in sent])
        assert np.all(goals <= HIGH) and np.all(goals >= LOW)
    # What a controller is made of: no SciPy, no matplotlib in its process (numpy's
    # own OpenBLAS is called libscipy_openblas: the packages' directories tell).
    with open(f'/proc/{rig.ctrl.pid}/maps') as maps:
        mapped = maps.read()
    assert f'{os.sep}scipy{os.sep}' not in mapped
    assert f'{os.sep}matplotlib{os.sep}' not in mapped
    assert rig.ctrl.alive() and rig.arm.alive()


def last_moving(rig):
    """Return the receive time of the last non-zero velocity command."""
    return [t for t, v in rig.sent() if np.any(v != 0.0)][-1]


def stop_after(rig, since_s):
    """Return the receive time of the first all-zero velocity command after ``since_s``."""
    return next((t for t, v in rig.sent() if t >= since_s and np.all(v == 0.0)), None)


def assert_the_arm_stays_still(rig, seconds=1.0):
    since = len(rig.states)
    rig.probe.spin_for(seconds)
    positions = rig.positions(since)
    assert len(positions) > 10 and np.all(positions == positions[0]), positions


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_a_controller_signalled_mid_move_commands_the_arm_to_stop(start_node, probe, signum):
    # Sending nothing more is not enough: the arm would keep its last velocity.
    rig = Rig(start_node, probe, initial=MID)
    rig.start_babbling()
    rig.babble_for(1.0)
    assert rig.moving(), rig.ctrl.log()
    signalled = time.time()
    rig.ctrl.signal(signum)
    rig.probe.spin_for(1.0, PERIOD_S, lambda: rig.babble.publish(
        float_array(probe, [1.0] * 4)))
    assert rig.ctrl.wait(timeout_s=30.0) == 0, rig.ctrl.log()
    stopped = stop_after(rig, signalled)
    assert stopped is not None, rig.ctrl.log()
    assert np.all(rig.sent()[-1][1] == 0.0)          # the stop is the last word
    print(f'{signal.Signals(signum).name}: stop received {1000 * (stopped - signalled):.1f} '
          'ms after the signal')
    assert 'the arm was commanded to stop' in rig.ctrl.log()
    assert_the_arm_stays_still(rig)
    assert_never_past_a_limit(rig)


def test_a_controller_whose_step_raises_stops_the_arm_and_saves_nothing(
        start_node, probe, tmp_path):
    here = os.path.dirname(os.path.abspath(__file__))
    checkpoint = tmp_path / 'dsm.npz'
    rig = Rig(start_node, probe, initial=MID, module='raising_controller',
              controller={'checkpoint': str(checkpoint)},
              env={'PYTHONPATH': os.pathsep.join([os.path.dirname(os.path.dirname(here)),
                                                  here]),
                   'RAISE_AFTER': '40'})
    rig.start_babbling()
    rig.babble_for(3.0)
    assert rig.ctrl.wait(timeout_s=30.0) == 1, rig.ctrl.log()
    log = rig.ctrl.log()
    assert 'the control step raised RuntimeError: injected failure at cycle 41' in log, log
    assert len(rig.sent()) >= 40 and np.all(rig.sent()[-1][1] == 0.0), rig.sent()[-3:]
    assert np.any(np.array([v for _, v in rig.sent()[:-2]]) != 0.0)  # it was moving
    assert not checkpoint.exists()      # a model that failed mid-step is not saved
    assert_the_arm_stays_still(rig)


def test_when_the_babbling_commands_stop_the_arm_is_stopped_after_the_timeout(
        start_node, probe):
    rig = Rig(start_node, probe, initial=MID)
    rig.start_babbling()
    rig.babble_for(1.0)
    assert rig.moving(), rig.ctrl.log()
    # Nothing more from the babbling. A loaded machine may run the controller late: wait
    # for the stop (the arm keeps sending its states), up to a bound that is behaviour.
    rig.probe.spin_until(lambda: stop_after(rig, last_moving(rig)) is not None, STOP_WAIT_S)
    moving = last_moving(rig)
    stopped = stop_after(rig, moving)
    assert stopped is not None, rig.ctrl.log()
    latency = stopped - moving
    print(f'babbling frozen: stop {1000 * latency:.1f} ms after the last command '
          f'(timeout {1000 * TIMEOUT_S:.0f} ms + period {1000 * PERIOD_S:.0f} ms)')
    # The stop comes after the timeout, not before.
    assert TIMEOUT_S - 0.05 < latency, latency
    # The log line is written just after the stop is sent.
    assert rig.ctrl.wait_log(r'stale inputs \(last joint_states', 10.0), rig.ctrl.log()
    assert 'babble_commands' in rig.ctrl.log()
    assert_the_arm_stays_still(rig)
    assert rig.ctrl.alive()
    # And it resumes when the inputs come back.
    since = len(rig.commands)
    rig.babble_for(0.5)
    assert any(np.any(v != 0.0) for _, v in rig.sent(since))


def test_when_the_joint_states_freeze_the_controller_commands_a_stop(start_node, probe):
    rig = Rig(start_node, probe, initial=MID)
    rig.start_babbling()
    rig.babble_for(1.0)
    assert rig.moving(), rig.ctrl.log()
    frozen = time.time()
    rig.arm.signal(signal.SIGSTOP)                   # its joint_states stop coming
    try:
        # The babbling goes on. The arm stays frozen until the stop comes (a resumed arm
        # would make the inputs fresh again), up to a bound that is behaviour: a
        # loaded machine may run the controller late.
        rig.babble_until(lambda: stop_after(rig, frozen) is not None, STOP_WAIT_S)
    finally:
        rig.arm.signal(signal.SIGCONT)
    stopped = stop_after(rig, frozen)
    assert stopped is not None, rig.ctrl.log()
    print(f'joint_states frozen: stop {1000 * (stopped - frozen):.1f} ms after the freeze')
    # Not before the timeout: the last state may have come up to a period before the
    # freeze.
    assert stopped - frozen > TIMEOUT_S - PERIOD_S - 0.01, stopped - frozen
    assert rig.ctrl.wait_log(r'stopped the arm: no command for', 10.0), rig.ctrl.log()


@pytest.mark.parametrize('params, named', [
    # 1.1908: the shoulder's published speed limit, 1.190799 rad/s, as the message prints it.
    ({'step': 0.5, 'controller.rate_hz': 100.0},
     ['step 0.5 rad x controller.rate_hz 100 = 50 rad/s', '1.1908 rad/s']),
    ({'step': 0.01, 'controller.rate_hz': 1000.0},
     ['step 0.01 rad x controller.rate_hz 1000 = 10 rad/s']),
    ({'controller.speed_limits': [1.0, 1.0]}, ["'speed_limits'", 'one per joint']),
    ({'controller.input_timeout_s': 0.001}, ["'controller.input_timeout_s'",
                                             'two control periods']),
], ids=['50rad_s', '10rad_s', 'two_limits', 'timeout'])
def test_absurd_parameters_are_refused_at_start_and_nothing_is_sent(
        start_node, probe, params, named):
    rig = Rig(start_node, probe, initial=MID, start_controller=False)
    assert probe.spin_until(lambda: rig.states, 60.0), rig.arm.log()
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/arm',
                      parameters=dict({'mode': 'realtime', 'controller.rate_hz': RATE_HZ},
                                      **params))
    rig.probe.publish_matched(rig.phase, probe.message('std_msgs/msg/String', data='babble'))
    rig.probe.spin_until(lambda: not ctrl.alive(), 60.0)
    assert ctrl.wait(timeout_s=30.0) == 1, ctrl.log()
    for text in named:
        assert text in ctrl.log(), ctrl.log()
    assert 'Traceback' not in ctrl.log()
    rig.babble_for(0.5)
    assert rig.sent() == []
    assert np.allclose(rig.positions()[-1], MID)
