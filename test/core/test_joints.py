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

"""The arm controller's joints: joint_states read by name, the unused held on every interface."""

import math
from types import SimpleNamespace

from katana_sm.core.config import ConfigError
from katana_sm.core.controller import ControllerConfig, ControllerCore
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.joints import JointSet, JointSetMismatch, JointStateError
from katana_sm.core.katana import JOINT_NAMES, katana_space
from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS, STACK_JOINT_NAMES
from katana_sm.ros.messages import read_joint_positions
import numpy as np
import pytest

WRIST_ROLL = ARM_CONTROLLER_JOINTS[4]
THETA = np.array([0.1, 0.9, -0.3, 0.4])
NAN = math.nan


def stack_joint_state(theta=THETA, roll=0.7, fingers=(0.2, 0.25), order=None):
    """A joint_states as the Katana stack's broadcaster sends it: 7 joints, NaN efforts."""
    names = list(STACK_JOINT_NAMES)
    positions = list(theta) + [roll] + list(fingers)
    velocities = [0.0] * 5 + [NAN, NAN]
    if order is not None:
        names = [names[i] for i in order]
        positions = [positions[i] for i in order]
        velocities = [velocities[i] for i in order]
    return SimpleNamespace(name=names, position=positions, velocity=velocities,
                           effort=[NAN] * 7)


def katana_core(interface='velocity', joints=ARM_CONTROLLER_JOINTS, **kw):
    return ControllerCore(DynamicSensoryMotor(katana_space(), DSMConfig()),
                          ControllerConfig(interface=interface, joints=tuple(joints), **kw),
                          realtime=False)


def test_joint_states_in_another_order_with_fingers_are_read_by_name():
    joints = JointSet(ARM_CONTROLLER_JOINTS, JOINT_NAMES)
    msg = stack_joint_state(order=[6, 4, 2, 0, 5, 1, 3])
    full = joints.read(msg.name, msg.position)
    np.testing.assert_array_equal(full, list(THETA) + [0.7])
    np.testing.assert_array_equal(joints.model_positions(full), THETA)


def test_nan_velocities_and_efforts_of_the_stack_are_ignored():
    msg = stack_joint_state()
    theta = katana_core().read_joints(msg.name, msg.position)
    np.testing.assert_array_equal(theta, THETA)
    # What the babbling node and the reaching task read through is as content.
    np.testing.assert_array_equal(read_joint_positions(msg, JOINT_NAMES), THETA)


def test_a_used_joint_without_a_finite_position_is_a_bad_message():
    joints = JointSet(ARM_CONTROLLER_JOINTS, JOINT_NAMES)
    msg = stack_joint_state(theta=[0.1, NAN, -0.3, 0.4])
    with pytest.raises(JointStateError, match='katana_motor2_lift_joint'):
        joints.read(msg.name, msg.position)


def test_an_unused_joint_without_a_finite_position_is_read_but_cannot_be_latched():
    joints = JointSet(ARM_CONTROLLER_JOINTS, JOINT_NAMES)
    msg = stack_joint_state(roll=NAN)
    full = joints.read(msg.name, msg.position)
    np.testing.assert_array_equal(joints.model_positions(full), THETA)
    with pytest.raises(JointStateError, match=WRIST_ROLL):
        joints.latch(full)


def test_a_missing_controller_joint_is_an_error_naming_both_lists():
    joints = JointSet(ARM_CONTROLLER_JOINTS, JOINT_NAMES)
    names = list(JOINT_NAMES) + list(STACK_JOINT_NAMES[5:])
    with pytest.raises(JointSetMismatch) as err:
        joints.read(names, [0.0] * len(names))
    text = str(err.value)
    assert f"lacks ['{WRIST_ROLL}']" in text
    assert str(list(ARM_CONTROLLER_JOINTS)) in text and str(names) in text
    assert 'controller.joints' in text


def test_a_missing_model_joint_is_the_same_mismatch():
    joints = JointSet(JOINT_NAMES, JOINT_NAMES)
    with pytest.raises(JointSetMismatch, match='katana_motor4_lift_joint'):
        joints.read(JOINT_NAMES[:3], [0.0] * 3)


def test_malformed_joint_states_are_refused_saying_why():
    joints = JointSet(JOINT_NAMES, JOINT_NAMES)
    with pytest.raises(JointStateError, match='4 names but 3 positions'):
        joints.read(JOINT_NAMES, [0.0] * 3)
    with pytest.raises(JointStateError, match='more than once'):
        joints.read(JOINT_NAMES + JOINT_NAMES[:1], [0.0] * 5)


def test_bad_joint_sets_are_refused_naming_the_joint():
    with pytest.raises(ValueError, match='katana_motor4_lift_joint'):
        JointSet(JOINT_NAMES[:3], JOINT_NAMES)
    with pytest.raises(ValueError, match='more than once'):
        JointSet(JOINT_NAMES + JOINT_NAMES[:1], JOINT_NAMES)
    with pytest.raises(ConfigError, match="'joints'.*more than once"):
        ControllerConfig(joints=JOINT_NAMES + JOINT_NAMES[:1])
    with pytest.raises(ConfigError, match="'controller.joints'.*katana_motor4_lift_joint"):
        katana_core(joints=JOINT_NAMES[:3] + (WRIST_ROLL,))


def test_the_unused_joints_are_latched_once_where_the_arm_reported_them():
    joints = JointSet(ARM_CONTROLLER_JOINTS, JOINT_NAMES)
    assert not joints.latched
    with pytest.raises(RuntimeError, match='latch'):
        joints.positions(THETA)
    first = stack_joint_state(roll=0.7)
    assert joints.latch(joints.read(first.name, first.position))
    assert joints.held == {WRIST_ROLL: 0.7}
    # A later report (the roll crept) changes nothing: latched then, held there.
    later = stack_joint_state(roll=0.9)
    assert not joints.latch(joints.read(later.name, later.position))
    np.testing.assert_array_equal(joints.positions(THETA), list(THETA) + [0.7])


@pytest.mark.parametrize('interface', ['position', 'trajectory'])
def test_every_position_command_holds_the_unused_joint_at_its_latch(interface):
    core = katana_core(interface)
    msg = stack_joint_state(roll=0.7)
    theta = core.read_joints(msg.name, msg.position)
    core.set_phase('babble')
    for step in range(5):
        command = core.step(theta, np.zeros(3), babble=[1.0, -1.0, 1.0, 0.0])
        if interface == 'position':
            sent = core.to_position(theta, command)
        else:
            sent, _ = core.to_trajectory(theta, command)
        core.sent(step * 0.01)
        assert sent.shape == (5,)
        assert sent[4] == 0.7
        assert sent[0] > theta[0] and sent[1] < theta[1] and sent[3] == theta[3]
        # The arm's roll drifts in its reports; the command does not follow it.
        msg = stack_joint_state(theta=sent[:4], roll=0.7 + 0.01 * (step + 1))
        theta = core.read_joints(msg.name, msg.position)
    stop = core.stop(theta)
    assert stop.shape == (5,) and stop[4] == 0.7
    np.testing.assert_allclose(stop[:4], theta, atol=0.0)


def test_velocity_commands_cover_every_joint_with_zero_for_the_unused():
    core = katana_core('velocity')
    msg = stack_joint_state()
    theta = core.read_joints(msg.name, msg.position)
    core.set_phase('babble')
    velocity = core.to_velocity(theta, core.step(theta, np.zeros(3), babble=[1, 1, -1, 1]))
    assert velocity.shape == (5,) and velocity[4] == 0.0
    np.testing.assert_allclose(velocity[:4], [1.0, 1.0, -1.0, 1.0], rtol=1e-12)
    np.testing.assert_array_equal(core.stop(theta), np.zeros(5))


def test_the_controllers_joint_order_is_the_commands_order():
    # An arm controller that lists the wrist roll first and the pan last.
    order = (WRIST_ROLL,) + JOINT_NAMES[1:] + JOINT_NAMES[:1]
    core = katana_core('position', joints=order)
    msg = stack_joint_state(roll=0.7)
    theta = core.read_joints(msg.name, msg.position)
    goal = core.to_position(theta, np.zeros(4))
    np.testing.assert_array_equal(goal, [0.7, THETA[1], THETA[2], THETA[3], THETA[0]])
    assert core.joints.controller_joints == order


def test_with_the_default_joints_commands_are_the_models_own():
    core = katana_core('position', joints=JOINT_NAMES)
    goal = core.to_position(THETA, np.array([1.0, 0.0, 0.0, -1.0]))
    np.testing.assert_allclose(goal, THETA + [0.01, 0.0, 0.0, -0.01], atol=1e-15)
