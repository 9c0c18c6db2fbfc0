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

"""The Katana 400 6M180 stack as arm_sim emulates it: its joints, its controller, its arm."""

import math
import os
from types import SimpleNamespace

from katana_sm.core.config import ConfigError, override
from katana_sm.core.jtc import TrajectoryRefused
from katana_sm.core.katana import JOINT_NAMES, KatanaArm, VARIANTS
from katana_sm.core.katana_stack import (ARM_CONTROLLER_JOINTS, KatanaStackArm,
                                         KatanaStackConfig, STACK_JOINT_NAMES)
from katana_sm.ros.params import load_params_file
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: The stack's arm is the 400 6M180.
ARM_400 = VARIANTS[400]
MID = KatanaArm(variant=400).mid_posture()


def trajectory(names, positions, t):
    whole = math.floor(t)
    return SimpleNamespace(
        joint_names=list(names), header=SimpleNamespace(stamp=SimpleNamespace(sec=0, nanosec=0)),
        points=[SimpleNamespace(positions=list(positions), velocities=[], accelerations=[],
                                effort=[], time_from_start=SimpleNamespace(
                                    sec=whole, nanosec=int(round((t - whole) * 1e9))))])


def test_the_defaults_are_the_stacks_and_the_params_file_says_the_same():
    config = KatanaStackConfig()
    assert config.joint_names == JOINT_NAMES + ('katana_motor5_wrist_roll_joint',
                                                'katana_r_finger_joint', 'katana_l_finger_joint')
    assert config.arm_joints == config.joint_names[:5]
    assert config.topic == 'arm_controller/joint_trajectory'
    assert not config.allow_partial_joints_goal and config.allow_nonzero_velocity_at_trajectory_end
    assert KatanaStackArm(config, MID).body.links[2] == 0.191  # the 400's forearm
    values = load_params_file(os.path.join(ROOT, 'config', 'katana_stack.yaml'), '/arm_sim')
    assert values['emulate'] == 'katana_stack' and values['rate_hz'] == 7.0
    assert values['arm.variant'] == 400
    stack = {k[len('stack.'):]: v for k, v in values.items() if k.startswith('stack.')}
    assert override(KatanaStackConfig(), stack) == config
    # In an arm's namespace too, for a graph of several arms.
    assert load_params_file(os.path.join(ROOT, 'config', 'katana_stack.yaml'),
                            '/dsm/arm_sim') == values


def test_every_controller_and_the_task_drive_the_stack_alike_in_its_params_file():
    from katana_sm.core.strategies import STRATEGIES
    path = os.path.join(ROOT, 'config', 'katana_stack.yaml')
    sections = [load_params_file(path, f'{s.namespace}/{s.executable}') for s in STRATEGIES]
    first = sections[0]
    assert all(values == first for values in sections[1:]), sections
    assert first['controller.joints'] == list(ARM_CONTROLLER_JOINTS)
    assert first['controller.rate_hz'] == 7.0 and first['arm.variant'] == 400
    assert first['controller.trajectory_horizon_s'] == pytest.approx(2.0 / 7.0, abs=1e-15)
    assert first['trajectory_controller'] == 'arm_controller'
    # The task records its targets within the workspace the controllers keep.
    task = load_params_file(path, '/reaching_task')
    workspace = {k[len('controller.'):]: v for k, v in first.items()
                 if k.startswith('controller.workspace.')}
    assert workspace and {k: task[k] for k in workspace} == workspace
    assert task['rate_hz'] == 7.0 and task['arm.variant'] == 400
    assert load_params_file(path, '/babbling')['rate_hz'] == 7.0


@pytest.mark.parametrize('values, key, words', [
    ({'arm_joints': JOINT_NAMES[:3]}, 'arm_joints', 'katana_motor4_lift_joint'),
    ({'joint_names': JOINT_NAMES[1:]}, 'joint_names', 'katana_motor1_pan_joint'),
    ({'arm_joints': ARM_CONTROLLER_JOINTS + ('elsewhere',)}, 'arm_joints', 'elsewhere'),
    ({'other_positions': (0.0,)}, 'other_positions', 'needs 3 positions'),
    ({'arm_controller': '/'}, 'arm_controller', 'controller name'),
    ({'joint_names': STACK_JOINT_NAMES + STACK_JOINT_NAMES[:1]}, 'joint_names', 'more than once'),
])
def test_bad_stack_parameters_name_the_key(values, key, words):
    with pytest.raises(ConfigError, match=f"'stack.{key}'.*{words}"):
        override(KatanaStackConfig(), values, prefix='stack.')


def test_seven_joints_are_reported_with_nan_efforts_and_the_fingers_still():
    arm = KatanaStackArm(KatanaStackConfig(other_positions=(0.3, 0.1, -0.2)), MID)
    names, positions, velocities, efforts = arm.joint_state()
    assert names == list(STACK_JOINT_NAMES)
    np.testing.assert_array_equal(positions, list(MID) + [0.3, 0.1, -0.2])
    assert len(efforts) == 7 and all(math.isnan(e) for e in efforts)
    arm.receive(trajectory(ARM_CONTROLLER_JOINTS, list(MID + 0.1) + [0.5], 0.5), 0.0)
    for k in range(10):
        arm.update(k / 7.0, 1 / 7.0)
    _, positions, velocities, _ = arm.joint_state()
    np.testing.assert_allclose(positions, list(MID + 0.1) + [0.5, 0.1, -0.2], atol=1e-12)
    assert velocities[5:] == [0.0, 0.0]


def test_a_four_joint_trajectory_is_refused_counted_and_the_arm_stays():
    arm = KatanaStackArm(KatanaStackConfig(), MID)
    with pytest.raises(TrajectoryRefused, match="Joints on incoming trajectory don't match"):
        arm.receive(trajectory(JOINT_NAMES, MID + 0.2, 0.3), 0.0)
    for k in range(5):
        arm.update(k / 7.0, 1 / 7.0)
    np.testing.assert_array_equal(arm.positions(), MID)
    assert (arm.accepted, arm.refused) == (0, 1)
    assert arm.last_refusal == "Joints on incoming trajectory don't match the controller joints."


def test_the_arm_answers_one_update_after_the_command_as_hardware_does():
    late = KatanaStackArm(KatanaStackConfig(), MID)
    now = KatanaStackArm(KatanaStackConfig(), MID, one_period_late=False)
    goal = list(MID + 0.3) + [0.0]
    for arm in (late, now):
        arm.receive(trajectory(ARM_CONTROLLER_JOINTS, goal, 3 / 7.0), 0.0)
    seen = {id(arm): [] for arm in (late, now)}
    for k in range(6):
        for arm in (late, now):
            arm.update(k / 7.0, 1 / 7.0)
            seen[id(arm)].append(arm.positions()[0])
    progress = (np.array(seen[id(now)]) - MID[0]) / 0.3
    np.testing.assert_allclose(progress, [1 / 3, 2 / 3, 1, 1, 1, 1], atol=1e-12)
    np.testing.assert_allclose(seen[id(late)], [MID[0]] + seen[id(now)][:-1], atol=1e-12)


def test_nothing_is_clamped_and_the_worst_excess_is_kept():
    arm = KatanaStackArm(KatanaStackConfig(), MID, one_period_late=False)
    past = MID.copy()
    past[1] = ARM_400.joint_high[1] + 0.25
    # Due within the update's period: the arm is there at its end.
    arm.receive(trajectory(ARM_CONTROLLER_JOINTS, list(past) + [0.0], 0.1), 0.0)
    arm.update(0.0, 1 / 7.0)
    np.testing.assert_allclose(arm.positions(), past, atol=1e-12)
    assert arm.beyond_limits == pytest.approx(0.25, abs=1e-12)
    assert arm.beyond_limits_joint == 'katana_motor2_lift_joint'
    # Shoulder: (2.20 + 0.25 - 1.0324) rad in one 1/7 s period, against its 1.190799 rad/s.
    assert arm.speed_ratio == pytest.approx((past[1] - MID[1]) * 7.0 / ARM_400.speed_limits[1],
                                            rel=1e-12)


def test_the_wrist_roll_limit_is_watched_too():
    arm = KatanaStackArm(KatanaStackConfig(), MID, one_period_late=False)
    arm.receive(trajectory(ARM_CONTROLLER_JOINTS, list(MID) + [3.0], 1.0), 0.0)
    for k in range(10):
        arm.update(k / 7.0, 1 / 7.0)
    assert arm.beyond_limits == pytest.approx(3.0 - ARM_400.wrist_roll_limits[1], abs=1e-12)
    assert arm.beyond_limits_joint == 'katana_motor5_wrist_roll_joint'


def test_the_hand_is_the_400s_and_the_roll_does_not_move_it():
    arm = KatanaStackArm(KatanaStackConfig(), MID, one_period_late=False)
    np.testing.assert_allclose(arm.hand(), KatanaArm(variant=400).forward(MID),
                               rtol=0, atol=1e-15)
    assert not np.allclose(arm.hand(), KatanaArm().forward(MID), atol=1e-3)
    before = arm.hand()
    arm.receive(trajectory(ARM_CONTROLLER_JOINTS, list(MID) + [1.0], 0.1), 0.0)
    arm.update(0.0, 1 / 7.0)
    assert arm.joint_state()[1][4] == 1.0
    np.testing.assert_array_equal(arm.hand(), before)
    arm.attach_tool(0.15)
    assert np.linalg.norm(arm.hand() - before) == pytest.approx(0.15, rel=1e-12)


def test_moving_the_arm_drops_the_trajectory_and_holds_the_new_posture():
    arm = KatanaStackArm(KatanaStackConfig(), MID)
    arm.receive(trajectory(ARM_CONTROLLER_JOINTS, list(MID + 0.5) + [0.0], 2.0), 0.0)
    arm.update(0.0, 1 / 7.0)
    arm.update(1 / 7.0, 1 / 7.0)
    start = MID - 0.2
    arm.move_to(start)
    for k in range(2, 8):
        arm.update(k / 7.0, 1 / 7.0)
    np.testing.assert_allclose(arm.positions(), start, atol=1e-12)
