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
The hardware graph, as it ships, drives the Katana 400 6M180 stack's emulation.

``graphs.graph('hardware', arguments={'model': 'dsm'})`` (what ``ros2 launch
katana_sm hardware.launch.py model:=dsm`` and ``katana-sm launch hardware
model:=dsm`` start) on rclpy in real time, against ``arm_sim`` with
``config/katana_stack.yaml`` in the root namespace (the stack's own topics: its 7 Hz
``/joint_states`` with seven joints, ``/arm_controller/joint_trajectory``, and the
true ``/hand_position`` standing in for the camera tracker). What a test must set
beside it: its domain, its output directory, the wrist roll where the arm leaves it
(0.3 rad, so that holding it is not holding zero), a protocol compressed to what
``make test`` can afford (:data:`SHORT_YAML`) and the rate: the graph's ``rate_hz``
argument and the stack's at 21 Hz (:data:`RATE_HZ`), three times the stack's 7 Hz, so
that its 448 periods take 21 s, not 64. The 7 Hz defaults have their own tests: the
graph's in ``test/test_launch_files.py``, the stack's joint states at 7 Hz in
``test/integration/test_stack_emulation.py``, three stacks at 7 Hz in
``test_paper_graph_stack.py``. Then, the protocol done and
the babbling still running: the babbling frozen (a stale input), then the controller
sent SIGTERM, as issue 13's safety tests do against the forward-controller arm.
Last, the graph's controller and babbling, three arguments away (``interface:=velocity
rate_hz:=50 joints:=model``), drive today's other arm: ``arm_sim`` behind a forward
velocity controller over four joints.

The bounds come from runs at 7 Hz on this 2-core machine shared with other engineers'
work (load 5 to 35): 445-455 trajectories accepted, none refused, in 72-77 s; DSM's
error 272 mm before babbling (the harness's too: the same task) and 37.4-75.4 mm after
(docs/hardware.md gives the numbers and the commands). At 21 Hz: see
:func:`test_the_hand_reaches_the_targets`.
"""

import csv
import os
import signal
import time

from katana_sm import graphs
from katana_sm.core.katana import KatanaArm, VARIANTS
from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS, STACK_JOINT_NAMES
from katana_sm.core.workspace import TOLERANCE_M, Workspace, WorkspaceConfig
from katana_sm.ros.launcher import NodeSpec
from nodes_support import diagnostics, NodeProcess
import numpy as np
import pytest

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(400)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
STACK_YAML = os.path.join(ROOT, 'config', 'katana_stack.yaml')
#: The rate of this graph and its stack (Hz): the stack's 7 Hz, three times faster.
RATE_HZ = 21.0
PERIOD_S = 1.0 / RATE_HZ
#: The controller's input timeout: ten control periods.
TIMEOUT_S = 10 * PERIOD_S
WRIST_ROLL_RAD = 0.3
ARM_YAML = f"""
/**/arm_sim:
  ros__parameters:
    rate_hz: {RATE_HZ}
    stack:
      other_positions: [{WRIST_ROLL_RAD}, 0.0, 0.0]
"""
#: 280 babbling steps, evaluations at 0 and 280 of 84 iterations and 3 stops: 448
#: control periods, 21 s at 21 Hz (64 s at 7 Hz); no tool.
STEPS, ITERATIONS, STOPS = 280, 84, 3
EVALUATIONS = (0, STEPS)
SHORT_YAML = f"""
/reaching_task:
  ros__parameters:
    start_delay_s: 2.0
    steps: {STEPS}
    eval:
      every: {STEPS}
      iterations: {ITERATIONS}
      stops: {STOPS}
    tool:
      at_step: 100000
"""
#: What katana_stack.yaml keeps the arm within.
WORKSPACE = WorkspaceConfig(enabled=True, table_z_m=0.0, table_margin_m=0.1,
                            hand_low=(-0.85, -0.85, 0.0), hand_high=(0.85, 0.85, 1.05))


def still_between(states, start_s, end_s):
    """Return the arm joints' positions received in ``[start_s, end_s]``."""
    return np.array([list(m.position)[:5] for t, m in states if start_s <= t <= end_s])


def moved_since(states, start_s):
    """Say whether an arm joint moved in the states received since ``start_s``."""
    seen = still_between(states, start_s, time.time())
    return len(seen) > 1 and np.ptp(seen, axis=0).max() > 0.0


def run_hardware_graph(tmp, arguments=None, protocol_yaml=SHORT_YAML, timeout_s=300.0):
    """
    Run the hardware graph against the emulated stack; then freeze babbling, SIGTERM.

    :param arguments: the graph's launch arguments (default: ``model:=dsm`` and
        ``rate_hz:=`` :data:`RATE_HZ`).
    :param protocol_yaml: a params file's text given after the graph's own files.
    :param timeout_s: how long the protocol may take.
    :return: what the probe received, the times of each act, exit codes, logs, CSV rows.
    """
    from node_harness import Probe
    (tmp / 'arm.yaml').write_text(ARM_YAML)
    (tmp / 'short.yaml').write_text(protocol_yaml)
    csv_path = tmp / 'metrics.csv'
    probe = Probe()
    states = probe.listen('sensor_msgs/msg/JointState', '/joint_states', depth=1000)
    diags = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/diagnostics')
    sent = probe.listen('trajectory_msgs/msg/JointTrajectory',
                        '/arm_controller/joint_trajectory', depth=1000)
    stack = NodeProcess(NodeSpec('katana_sm.nodes.arm_sim',
                                 params_files=(STACK_YAML, str(tmp / 'arm.yaml'))),
                        tmp / 'arm_sim.log')
    arguments = arguments or {'model': 'dsm', 'rate_hz': str(RATE_HZ)}
    specs = graphs.graph('hardware', arguments=arguments,
                         params_files=(str(tmp / 'short.yaml'),), csv_path=str(csv_path))
    nodes = {}
    out = {'states': states, 'diags': diags, 'sent': sent, 'specs': specs}
    try:
        assert probe.spin_until(lambda: states, 60.0), stack.log()
        for spec in specs:
            nodes[spec.executable] = NodeProcess(spec, tmp / f'{spec.executable}.log')
        conductor = nodes['reaching_task']
        controller = next(n for label, n in nodes.items() if label.endswith('_controller'))
        started = time.monotonic()
        done = probe.spin_until(lambda: not conductor.alive(), timeout_s)
        out['wall_s'] = time.monotonic() - started
        out['code'] = conductor.wait(timeout_s=10.0) if done else None
        out['protocol_end_s'] = time.time()
        # Babbling goes on after the protocol: freeze it while the arm moves (a babbling
        # hold may keep every joint still for a while), then let it go again.
        probe.spin_for(1.5)
        probe.spin_until(lambda: moved_since(states, time.time() - 1.5), 20.0)
        out['frozen_s'] = time.time()
        nodes['babbling'].signal(signal.SIGSTOP)
        try:
            probe.spin_for(TIMEOUT_S + 2.5)
        finally:
            out['thawed_s'] = time.time()
            nodes['babbling'].signal(signal.SIGCONT)
        probe.spin_for(1.0)
        probe.spin_until(lambda: moved_since(states, out['thawed_s'] + 0.5), 20.0)
        probe.spin_for(0.5)
        out['terminated_s'] = time.time()
        controller.signal(signal.SIGTERM)
        out['controller_code'] = controller.wait(timeout_s=30.0)
        probe.spin_for(3.0)
        out['end_s'] = time.time()
    finally:
        out['codes'] = {label: node.stop(grace_s=5.0) for label, node in nodes.items()}
        stack.stop(grace_s=5.0)
        probe.close()
    out['logs'] = {label: node.log() for label, node in nodes.items()}
    out['logs']['arm_sim'] = stack.log()
    with open(csv_path, newline='') as stream:
        out['rows'] = list(csv.DictReader(stream))
    return out


@pytest.fixture(scope='module')
def hardware_run(tmp_path_factory, loopback_node_domain):
    return run_hardware_graph(tmp_path_factory.mktemp('hardware'))


def stack_diagnostics(run, before_s=None):
    """Return the arm's last diagnostics (received before ``before_s``, if given)."""
    said = [diagnostics(m)['arm_sim'] for t, m in run['diags']
            if 'arm_sim' in diagnostics(m) and (before_s is None or t <= before_s)]
    assert said, run['logs']['arm_sim']
    return said[-1]


def test_the_graph_runs_the_protocol_and_the_stack_accepts_every_trajectory(hardware_run):
    run = hardware_run
    assert run['code'] == 0, run['logs']['reaching_task']
    assert 'protocol done' in run['logs']['reaching_task']
    assert ('protocol: 280 babbling steps and 2 evaluations of 84 iterations, 448 periods '
            '(0.01 h at 21 Hz)') in run['logs']['reaching_task']
    said = stack_diagnostics(run, run['protocol_end_s'])
    accepted, refused = int(said['trajectories_accepted']), int(said['trajectories_refused'])
    periods = STEPS + len(EVALUATIONS) * ITERATIONS
    print(f"\nhardware graph, real time at {RATE_HZ:g} Hz: {run['wall_s']:.1f} s for "
          f'{periods} periods; {accepted} trajectories accepted, {refused} refused')
    assert refused == 0, said
    # Every babbling step and reaching iteration is a cycle, a trajectory each.
    assert accepted >= 0.8 * periods, (said, run['logs']['dsm_controller'])
    names = {tuple(m.joint_names) for _, m in run['sent']}
    assert names == {tuple(ARM_CONTROLLER_JOINTS)}, names
    assert all(list(m.name) == list(STACK_JOINT_NAMES) for _, m in run['states'][-50:])


def test_the_hand_reaches_the_targets(hardware_run):
    rows = {int(r['step']): r for r in hardware_run['rows'] if r['model'] == 'DSM'}
    assert sorted(rows) == list(EVALUATIONS), hardware_run['rows']
    for step, row in sorted(rows.items()):
        print(f"DSM step {step}: {1000 * float(row['mean_m']):.1f} mm mean error, "
              f"{row['neurons']} neurons, {row['missing']} of {row['stops']} stops missing")
        assert row['stops'] == str(STOPS) and int(row['missing']) == 0, row
    first, last = float(rows[0]['mean_m']), float(rows[STEPS]['mean_m'])
    assert rows[0]['neurons'] == '0' and int(rows[STEPS]['neurons']) > 0
    assert last < 0.5 * first, (first, last)
    # Measured 37.4-41.9 mm (62 neurons) at load 5-15, 75.4 mm (71) at load 35, where
    # the harness, on the same seed, arm and steps, says 23.7 mm (67): real time learns
    # from a stream a period late at times, more so on a loaded machine
    # (test_graph_realtime saw DSM up to 4x the harness there).
    assert last < 0.12, last


def test_no_joint_limit_nor_workspace_limit_is_passed(hardware_run):
    positions = np.array([list(m.position) for _, m in hardware_run['states']])
    arm = KatanaArm(variant=400)
    low, high = np.array(VARIANTS[400].joint_low), np.array(VARIANTS[400].joint_high)
    assert len(positions) > 400
    theta = positions[:, :4]
    assert np.all(theta <= high + 1e-9), (theta.max(axis=0) - high)
    assert np.all(theta >= low - 1e-9), (low - theta.min(axis=0))
    violations = Workspace(WORKSPACE, arm).violations(theta)
    assert np.all(violations <= TOLERANCE_M), violations.max(axis=0)
    said = stack_diagnostics(hardware_run)
    assert float(said['beyond_limits_rad']) <= 0.0, said
    # The arm did go places: not held still by the workspace.
    assert np.all(np.ptp(theta, axis=0) > 0.1), np.ptp(theta, axis=0)


def test_the_wrist_roll_is_held_where_the_arm_was(hardware_run):
    positions = np.array([list(m.position) for _, m in hardware_run['states']])
    np.testing.assert_array_equal(positions[:, 4], WRIST_ROLL_RAD)
    roll = np.array([[p.positions[4] for p in m.points] for _, m in hardware_run['sent']])
    assert len(roll) > 100
    np.testing.assert_array_equal(roll, WRIST_ROLL_RAD)


def test_a_stale_babbling_stops_the_arm_and_it_resumes(hardware_run):
    run = hardware_run
    frozen, thawed = run['frozen_s'], run['thawed_s']
    before = still_between(run['states'], frozen - 1.5, frozen)
    assert np.ptp(before, axis=0).max() > 0.0, 'the arm was not moving before the freeze'
    # The stop comes after the timeout and a period; then the JTC holds it.
    after = still_between(run['states'], frozen + TIMEOUT_S + 3 * PERIOD_S + 0.3, thawed)
    assert len(after) >= 3, len(after)
    np.testing.assert_array_equal(after, np.broadcast_to(after[0], after.shape))
    log = run['logs']['dsm_controller']
    assert 'stopped the arm: no command for' in log and 'babble_commands' in log, log
    resumed = still_between(run['states'], thawed + 0.5, run['terminated_s'])
    assert np.ptp(resumed, axis=0).max() > 0.0, 'the arm did not resume'


def test_sigterm_stops_the_controller_cleanly_and_the_arm_with_it(hardware_run):
    run = hardware_run
    assert run['controller_code'] == 0, run['logs']['dsm_controller']
    assert 'the arm was commanded to stop' in run['logs']['dsm_controller']
    after = still_between(run['states'], run['terminated_s'] + 1.0, run['end_s'])
    assert len(after) >= 10, len(after)
    np.testing.assert_array_equal(after, np.broadcast_to(after[0], after.shape))
    said = stack_diagnostics(run)
    assert int(said['trajectories_refused']) == 0, said


def test_the_graphs_controller_drives_a_forward_velocity_controller_an_argument_away(
        start_node, probe):
    # Today's other arm: arm_sim behind ros2_control's forward velocity controller over
    # the four joints the models move, at 50 Hz; the graph's own controller and babbling.
    arm = start_node('katana_sm.nodes.arm_sim', parameters={
        'mode': 'realtime', 'rate_hz': 50.0, 'emulate': 'forward_controller',
        'arm.variant': 400})
    states = probe.listen('sensor_msgs/msg/JointState', '/joint_states', depth=1000)
    sent = probe.listen('std_msgs/msg/Float64MultiArray',
                        '/forward_velocity_controller/commands', depth=1000)
    diags = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/diagnostics')
    assert probe.spin_until(lambda: states, 60.0), arm.log()
    specs = graphs.graph('hardware', arguments={'model': 'dsm', 'interface': 'velocity',
                                                'rate_hz': '50', 'joints': 'model'})
    started = {spec.executable: NodeProcess(spec, arm.log_path + f'.{spec.executable}.log')
               for spec in specs if spec.executable in ('dsm_controller', 'babbling')}
    try:
        phase = probe.publisher('std_msgs/msg/String', '/experiment/phase')

        def babble_for(seconds):
            probe.spin_for(seconds, 0.2, lambda: phase.publish(
                probe.message('std_msgs/msg/String', data='babble')))

        deadline = time.monotonic() + 60.0
        while len(sent) <= 100 and time.monotonic() < deadline:
            babble_for(0.5)
        assert len(sent) > 100, started['dsm_controller'].log()
        start = len(states)
        babble_for(3.0)
        theta = np.array([list(m.position) for _, m in states[start:]])
        assert np.ptp(theta, axis=0).max() > 0.05, np.ptp(theta, axis=0)
        assert {len(m.data) for _, m in sent} == {4}
        started['dsm_controller'].signal(signal.SIGTERM)
        assert started['dsm_controller'].wait(timeout_s=30.0) == 0
        probe.spin_for(1.5)
        assert list(sent[-1][1].data) == [0.0] * 4
    finally:
        for node in started.values():
            node.stop(grace_s=5.0)
    said = [diagnostics(m)['arm_sim'] for _, m in diags if 'arm_sim' in diagnostics(m)]
    assert said and float(said[-1]['beyond_limits_rad']) <= 0.0, said[-1:]
    assert float(said[-1]['speed_ratio']) <= 1.0 + 1e-9, said[-1]
