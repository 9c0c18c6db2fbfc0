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

"""The controller refuses the wrong arm and keeps a real one out of the table."""

from katana_sm.core.config import ConfigError, override
from katana_sm.core.controller import ControllerConfig, ControllerCore, PostureError
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.katana import (DEFAULT_TOOL_LENGTH_M, JOINT_HIGH, JOINT_LOW, JOINT_NAMES,
                                   katana_space, KatanaArm)
from katana_sm.core.workspace import Workspace, WorkspaceConfig
import numpy as np
import pytest

LOW, HIGH = np.array(JOINT_LOW), np.array(JOINT_HIGH)
ARM = KatanaArm()
MARGIN = 0.05
# Upper arm 0.6 rad up, forearm level, hand pointing 0.9 rad down (a positive wrist pitch
# turns the hand down, as the published joint convention has it): the hand is lowest.
LOW_HAND = np.array([0.0, 0.6, -0.6, 0.9])


def random_postures(n, seed=0):
    return np.random.default_rng(seed).uniform(LOW, HIGH, (n, 4))


def table_under_hand(theta, clearance, **kw):
    """A workspace whose table is ``clearance`` below what the hand may go down to."""
    z = ARM.forward(theta)[2] - MARGIN - clearance
    return WorkspaceConfig(enabled=True, table_z_m=z, table_margin_m=MARGIN, **kw)


def core(workspace, interface='position', realtime=False, arm=None, **kw):
    return ControllerCore(DynamicSensoryMotor(katana_space(), DSMConfig()),
                          ControllerConfig(interface=interface, workspace=workspace, **kw),
                          realtime=realtime, arm=arm)


# -- the arm's joint frames ------------------------------------------------------------


@pytest.mark.parametrize('tool, variant', [(0.0, 300), (DEFAULT_TOOL_LENGTH_M, 300),
                                           (0.0, 400)])
def test_joint_frames_end_at_the_hand_and_are_a_link_length_apart(tool, variant):
    arm = KatanaArm(tool, variant=variant)
    theta = random_postures(50)
    frames = arm.joint_frames(theta)
    assert frames.shape == (50, 4, 3)
    np.testing.assert_allclose(frames[:, -1], arm.forward(theta), rtol=0, atol=1e-12)
    np.testing.assert_allclose(frames[:, 0], np.broadcast_to(arm.shoulder_m, (50, 3)),
                               rtol=0, atol=1e-12)
    gaps = np.linalg.norm(np.diff(frames, axis=1), axis=-1)
    np.testing.assert_allclose(gaps, np.broadcast_to(arm.lengths, (50, 3)), rtol=1e-12)
    np.testing.assert_allclose(arm.joint_frames(theta[0]), frames[0], rtol=0, atol=1e-15)


# -- the workspace's rules ----------------------------------------------------------------


def test_bad_workspace_parameters_name_the_key():
    with pytest.raises(ConfigError, match="'hand_high'.*empty"):
        WorkspaceConfig(hand_low=(0.0, 0.0, 0.0), hand_high=(0.5, -0.1, 0.5))
    with pytest.raises(ConfigError, match="'hand_low'.*3 values"):
        WorkspaceConfig(hand_low=(0.0, 0.0))
    with pytest.raises(ConfigError, match="'table_margin_m'"):
        WorkspaceConfig(table_margin_m=-0.01)
    with pytest.raises(ConfigError, match="'workspace.hand_high'.*no room"):
        override(ControllerConfig(), {'workspace.table_z_m': 0.5,
                                      'workspace.hand_high': [1.0, 1.0, 0.52]})
    assert not ControllerConfig().workspace.enabled


def test_the_elbow_the_wrist_and_the_hand_are_kept_above_the_table():
    # A table just under the shoulder, so that the elbow can reach it too.
    table = 0.15
    workspace = Workspace(WorkspaceConfig(enabled=True, table_z_m=table, table_margin_m=MARGIN),
                          ARM)
    theta = random_postures(4000, seed=1)
    frames = ARM.joint_frames(theta)
    above = np.all(frames[:, 1:, 2] >= table + MARGIN, axis=1)
    inside = np.array([workspace.inside(t) for t in theta])
    np.testing.assert_array_equal(inside, above)
    assert 0 < inside.sum() < len(theta)
    # An elbow below the plane alone is enough to be out.
    floor = table + MARGIN
    elbow_low = (frames[:, 1, 2] < floor) & np.all(frames[:, 2:, 2] >= floor, axis=1)
    assert elbow_low.any() and not inside[elbow_low].any()


def test_a_move_back_towards_the_workspace_is_admissible_a_move_further_out_is_not():
    workspace = Workspace(table_under_hand(LOW_HAND, clearance=-0.01), ARM)
    assert not workspace.inside(LOW_HAND)
    assert 'hand above the table (by 10.0 mm)' in workspace.describe(LOW_HAND)
    up, down = LOW_HAND - [0, 0, 0, 0.05], LOW_HAND + [0, 0, 0, 0.05]
    assert workspace.admissible(LOW_HAND, up)
    assert not workspace.admissible(LOW_HAND, down)


# -- the controller keeps it -------------------------------------------------------------


@pytest.mark.parametrize('interface', ['position', 'trajectory'])
def test_a_command_that_would_cross_the_table_is_not_sent(interface):
    ctl = core(table_under_hand(LOW_HAND, clearance=0.0005), interface)
    # Wrist pitch down (+1) lowers the hand through the plane; the pan moves along it.
    command = np.array([1.0, 0.0, 0.0, 1.0])
    if interface == 'position':
        sent = ctl.to_position(LOW_HAND, command)
    else:
        sent, _ = ctl.to_trajectory(LOW_HAND, command)
    assert sent[3] == LOW_HAND[3], 'the wrist that would take the hand down is held'
    assert sent[0] > LOW_HAND[0], 'the pan, which keeps the hand up, moves'
    assert ctl.workspace.inside(sent)
    assert ctl.workspace_holds == 1
    assert "held ['katana_motor4_lift_joint']" in ctl.last_workspace_hold
    # Unguarded, the same command would have crossed the plane.
    free = core(WorkspaceConfig(), interface)
    unguarded = (free.to_position(LOW_HAND, command) if interface == 'position'
                 else free.to_trajectory(LOW_HAND, command)[0])
    assert not ctl.workspace.inside(unguarded)


@pytest.mark.parametrize('realtime', [False, True])
def test_a_velocity_that_would_cross_the_table_is_zero_on_that_joint(realtime):
    ctl = core(table_under_hand(LOW_HAND, clearance=0.0005), 'velocity', realtime=realtime)
    velocity = ctl.to_velocity(LOW_HAND, np.array([1.0, 0.0, 0.0, 1.0]), state_age_s=0.005)
    assert velocity[3] == 0.0 and velocity[0] > 0.0
    # The guard runs on under what was sent, not what was asked.
    np.testing.assert_array_equal(ctl.guard.held, velocity)
    assert ctl.workspace_holds == 1


def test_in_real_time_the_workspace_looks_as_far_ahead_as_the_arm_may_run():
    command, age = np.array([0.0, 0.0, 0.0, 1.0]), 0.005  # the wrist takes the hand down
    free = core(WorkspaceConfig(), 'velocity', realtime=True)
    velocity, period = free.to_velocity(LOW_HAND, command, age)[:4], free.config.period_s

    def drop(lead):
        return ARM.forward(LOW_HAND)[2] - ARM.forward(LOW_HAND + velocity * lead)[2]

    # The table lies past one period's run, within the state's age and three periods'
    # (the last command may land a period late and be held a period more).
    clearance = 0.5 * (drop(period) + drop(age + 3.0 * period))
    assert drop(period) < clearance < drop(age + 3.0 * period)
    for realtime in (False, True):
        ctl = core(table_under_hand(LOW_HAND, clearance), 'velocity', realtime=realtime)
        sent = ctl.to_velocity(LOW_HAND, command, age)
        assert (sent[3] == 0.0) == realtime, (realtime, sent)


def test_the_hand_box_holds_the_joints_that_would_take_the_hand_out():
    hand = ARM.forward(LOW_HAND)
    box = WorkspaceConfig(enabled=True, table_z_m=-1.0, hand_low=(-1.0, -1.0, -1.0),
                          hand_high=(float(hand[0]) + 0.001, 1.0, 2.0))
    ctl = core(box)
    # Unfolding the wrist upwards (-1) pushes the hand forward out of the box.
    sent = ctl.to_position(LOW_HAND, np.array([0.0, 0.0, 0.0, -1.0]))
    np.testing.assert_array_equal(sent, LOW_HAND)
    assert 'hand x <= high' in ctl.last_workspace_hold


def test_the_hand_box_has_a_lower_side_too():
    hand = ARM.forward(LOW_HAND)
    box = WorkspaceConfig(enabled=True, table_z_m=-1.0,
                          hand_low=(float(hand[0]) + 0.01, -1.0, -1.0), hand_high=(1.0, 1.0, 2.0))
    workspace = Workspace(box, ARM)
    assert not workspace.inside(LOW_HAND)
    assert workspace.describe(LOW_HAND) == 'hand x >= low (by 10.0 mm)'


def test_the_most_joints_that_may_move_together_are_the_ones_kept():
    workspace = Workspace(table_under_hand(LOW_HAND, clearance=0.0005), ARM)
    # The pan and a lift that raises the hand a little may go together; the wrist
    # would take the hand through the table, which the lift does not make up for.
    displacement = np.array([0.01, 0.001, 0.0, 0.01])
    assert workspace.admissible(LOW_HAND, LOW_HAND + displacement * [1, 1, 0, 0])
    assert not workspace.admissible(LOW_HAND, LOW_HAND + displacement)
    assert workspace.allowed_joints(LOW_HAND, displacement).tolist() == [True, True, False,
                                                                         False]


def test_the_tool_is_kept_above_the_table_once_it_is_taken():
    tool_tip = KatanaArm(DEFAULT_TOOL_LENGTH_M).forward(LOW_HAND)[2]
    # A table the hand clears but the tool tip would not.
    config = WorkspaceConfig(enabled=True, table_z_m=float(tool_tip) - MARGIN + 0.003,
                             table_margin_m=MARGIN)
    ctl = core(config)
    down = np.array([0.0, 0.0, 0.0, 1.0])
    assert ctl.to_position(LOW_HAND, down)[3] > LOW_HAND[3]
    ctl.set_phase('tool')
    assert ctl.to_position(LOW_HAND, down)[3] == LOW_HAND[3]


@pytest.mark.parametrize('interface', ['velocity', 'position', 'trajectory'])
def test_whatever_the_commands_the_arm_never_leaves_the_workspace(interface):
    rng = np.random.default_rng(7)
    config = WorkspaceConfig(enabled=True, table_z_m=0.0, table_margin_m=MARGIN,
                             hand_low=(-0.2, -0.6, -1.0), hand_high=(0.6, 0.6, 0.9))
    ctl = core(config, interface)
    theta = np.array([0.0, 1.2, -0.4, -0.3])
    assert ctl.workspace.inside(theta)
    start = theta.copy()
    command = np.zeros(4)
    for step in range(3000):
        if step % 20 == 0:  # held for a while, as babbling does, so that it goes far
            command = rng.integers(-1, 2, 4).astype(float)
        if interface == 'velocity':
            theta = theta + ctl.to_velocity(theta, command) * ctl.config.period_s
        elif interface == 'position':
            theta = ctl.to_position(theta, command)
        else:
            theta = ctl.to_trajectory(theta, command)[0]
        assert ctl.workspace.inside(theta), ctl.workspace.describe(theta)
    assert ctl.workspace_holds > 0
    assert np.abs(theta - start).max() > 0.3, 'the arm still moved about'


def test_the_arms_own_geometry_is_the_one_kept_out_of_the_table():
    arm400 = KatanaArm(variant=400)
    theta = np.array([0.0, 0.2, -1.2, 0.0])
    # A table the 300's hand clears and the 400's longer forearm takes under it.
    z = float(ARM.forward(theta)[2]) - MARGIN - 0.001
    assert arm400.forward(theta)[2] < z + MARGIN
    config = WorkspaceConfig(enabled=True, table_z_m=z, table_margin_m=MARGIN)
    assert core(config).workspace.inside(theta)
    assert not core(config, arm=arm400).workspace.inside(theta)


# -- the wrong arm is not moved ------------------------------------------------------------


@pytest.mark.parametrize('joint, side', [(1, 'upper'), (2, 'lower')])
def test_a_posture_006_rad_past_a_limit_is_refused_naming_the_joint_and_both_values(joint,
                                                                                    side):
    ctl = core(WorkspaceConfig())
    theta = 0.5 * (LOW + HIGH)
    theta[joint] = HIGH[joint] + 0.06 if side == 'upper' else LOW[joint] - 0.06
    with pytest.raises(PostureError) as err:
        ctl.read_joints(JOINT_NAMES, theta)
    text = str(err.value)
    limit = HIGH[joint] if side == 'upper' else LOW[joint]
    assert JOINT_NAMES[joint] in text and f'{theta[joint]:.4f} rad' in text
    assert f'{side} limit {limit:.4f} rad' in text and '0.0600 rad beyond' in text


def test_a_posture_004_rad_past_a_limit_is_driven():
    ctl = core(WorkspaceConfig())
    theta = 0.5 * (LOW + HIGH)
    theta[1] = HIGH[1] + 0.04
    np.testing.assert_array_equal(ctl.read_joints(JOINT_NAMES, theta), theta)
    ctl.set_phase('babble')
    command = ctl.step(theta, np.zeros(3), babble=[0.0, -1.0, 0.0, 0.0])
    sent = ctl.to_position(theta, command)
    assert sent[1] <= HIGH[1], 'back within the limit, the guard as ever'


def test_a_refused_arm_stays_refused_and_no_command_is_made_for_it():
    ctl = core(WorkspaceConfig())
    bad = 0.5 * (LOW + HIGH)
    bad[0] = np.degrees(bad[0]) + 10.0  # degrees where radians were expected
    with pytest.raises(PostureError, match='katana_motor1_pan_joint'):
        ctl.read_joints(JOINT_NAMES, bad)
    good = 0.5 * (LOW + HIGH)
    ctl.set_phase('babble')
    for attempt in (lambda: ctl.read_joints(JOINT_NAMES, good),
                    lambda: ctl.step(good, np.zeros(3), babble=[1.0, 0, 0, 0]),
                    lambda: ctl.to_position(good, np.ones(4))):
        with pytest.raises(PostureError, match='katana_motor1_pan_joint'):
            attempt()
    assert not ctl.has_sent and ctl.model.n_neurons == 0


def test_the_posture_is_checked_before_the_first_command_not_only_at_start():
    ctl = core(WorkspaceConfig())
    ctl.read_joints(JOINT_NAMES, 0.5 * (LOW + HIGH))
    moved = 0.5 * (LOW + HIGH)
    moved[3] = LOW[3] - 0.3
    ctl.set_phase('babble')
    with pytest.raises(PostureError, match='katana_motor4_lift_joint.*lower limit'):
        ctl.step(moved, np.zeros(3), babble=[0.0, 0.0, 0.0, 1.0])
    # Once it drives the arm, the guard keeps the limits; the refusal is for a start.
    ok = core(WorkspaceConfig())
    ok.to_position(0.5 * (LOW + HIGH), np.zeros(4))
    ok.sent(0.0)
    ok.read_joints(JOINT_NAMES, moved)


def test_a_non_finite_posture_is_refused():
    with pytest.raises(PostureError, match='katana_motor3_lift_joint reports nan'):
        core(WorkspaceConfig()).check_posture([0.0, 1.0, np.nan, 0.0])


def test_the_posture_tolerance_is_a_parameter_naming_its_key():
    with pytest.raises(ConfigError, match="'posture_tolerance_rad'"):
        ControllerConfig(posture_tolerance_rad=-0.1)
    tight = core(WorkspaceConfig(), posture_tolerance_rad=0.0)
    theta = 0.5 * (LOW + HIGH)
    theta[1] = HIGH[1] + 0.001
    with pytest.raises(PostureError, match='0.0010 rad beyond'):
        tight.check_posture(theta)


# -- the reaching task recorded within the workspace ------------------------------------


def test_the_task_is_recorded_from_postures_within_the_workspace_only():
    from katana_sm.core.protocol import build_tasks, EvalConfig, ProtocolConfig, ToolConfig
    config = ProtocolConfig(steps=100, tool=ToolConfig(at_step=50),
                            eval=EvalConfig(iterations=600, stops=6))
    arm = KatanaArm(variant=400)
    tool_arm = arm.with_tool(config.tool.length)

    def tasks(workspace):
        rngs = np.random.SeedSequence(3).spawn(2)
        return build_tasks(config, arm, tool_arm, np.random.default_rng(rngs[0]),
                           np.random.default_rng(rngs[1]), workspace=workspace)
    # A hand box whose floor the free exploration from mid-range goes 10 cm below.
    free = tasks(None)
    floor = free['continuous'].targets[:, 2].min() + 0.1
    assert arm.forward(arm.mid_posture())[2] > floor + 0.1
    space = WorkspaceConfig(enabled=True, hand_low=(-1.0, -1.0, floor))
    kept = tasks(space)
    assert kept['continuous'].targets[:, 2].min() >= floor - 1e-9
    assert kept['continuous'].targets.shape == free['continuous'].targets.shape
    # With the tool, a stop is kept only if a posture within the workspace reaches it.
    tool_floor = Workspace(space, tool_arm)
    for target in kept['continuous_tool'].targets[kept['continuous_tool'].stop_start]:
        posture, ok = tool_arm.inverse(target, n_orientations=240)
        assert ok and tool_floor.inside(posture), target
