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

"""The Katana's kinematics: conventions, variants, Jacobian, sensor box, inverse kinematics."""

from katana_sm.core.config import ConfigError
from katana_sm.core.katana import (DEFAULT_TOOL_LENGTH_M, FOREARM_M, JOINT_HIGH, JOINT_LOW,
                                   JOINT_NAMES, KATANA_LINKS_M, katana_space, KatanaArm,
                                   SHOULDER_HEIGHT_M, SHOULDER_M, UPPER_ARM_M, VARIANTS,
                                   workspace_box, WRIST_TO_TCP_M)
import numpy as np
import pytest


def random_postures(n, seed=0, variant=300):
    rng = np.random.default_rng(seed)
    return rng.uniform(VARIANTS[variant].joint_low, VARIANTS[variant].joint_high, (n, 4))


def test_forward_kinematics_follows_the_documented_conventions():
    arm = KatanaArm()
    reach = UPPER_ARM_M + FOREARM_M + WRIST_TO_TCP_M
    np.testing.assert_allclose(arm.forward([0, 0, 0, 0]), [reach, 0, SHOULDER_HEIGHT_M],
                               atol=1e-12)
    # Upper arm straight up, the rest straight on: the hand is above the shoulder.
    np.testing.assert_allclose(arm.forward([0, np.pi / 2, 0, 0]),
                               [0, 0, SHOULDER_HEIGHT_M + reach], atol=1e-12)
    # Pan +pi/2 turns the forward arm to the left (+y, REP 103).
    np.testing.assert_allclose(arm.forward([np.pi / 2, 0, 0, 0]),
                               [0, reach, SHOULDER_HEIGHT_M], atol=1e-12)
    # Positive elbow angle bends the forearm upward.
    x = arm.forward([0, 0, np.pi / 2, 0])
    np.testing.assert_allclose(x, [UPPER_ARM_M, 0, SHOULDER_HEIGHT_M + FOREARM_M
                                   + WRIST_TO_TCP_M], atol=1e-12)
    # Positive wrist pitch bends the hand downward: the published descriptions turn
    # katana_motor4_lift_joint's frame by pi about x, so its axis is the elbow's reversed.
    x = arm.forward([0, 0, 0, np.pi / 2])
    np.testing.assert_allclose(x, [UPPER_ARM_M + FOREARM_M, 0,
                                   SHOULDER_HEIGHT_M - WRIST_TO_TCP_M], atol=1e-12)
    # Elbow up and wrist down by the same angle: the hand is parallel to the upper arm.
    x = arm.forward([0, 0.3, 0.5, 0.5])
    hand = x - arm.forward([0, 0.3, 0.5, 0.0]) + WRIST_TO_TCP_M * np.array(
        [np.cos(0.8), 0.0, np.sin(0.8)])
    np.testing.assert_allclose(hand, WRIST_TO_TCP_M * np.array([np.cos(0.3), 0.0, np.sin(0.3)]),
                               atol=1e-12)
    assert arm.space.joint_names == JOINT_NAMES


def test_tool_lengthens_the_last_segment():
    arm = KatanaArm(tool_length=0.15)
    # Wrist pitched down by pi/2 (positive, the published sign): the hand and the tool
    # hang straight down from the wrist.
    x = arm.forward([0, 0, 0, np.pi / 2])
    np.testing.assert_allclose(x, [UPPER_ARM_M + FOREARM_M, 0,
                                   SHOULDER_HEIGHT_M - WRIST_TO_TCP_M - 0.15], atol=1e-12)


def test_the_variants_differ_in_the_forearm_and_keep_their_published_limits():
    # Katana 300 6M180: uos/katana_driver katana_300_6m180.urdf.xacro; 400 6M180: the ROS 2
    # stack's katana_400_6m180.urdf.xacro (link3_length 0.191, pan from -3.05, shoulder to
    # 2.20). The wrist pitch's limits keep their published sign: -2.033309 .. 1.876133.
    small, large = KatanaArm(), KatanaArm(variant=400)
    assert small.links == (0.2015, 0.19, 0.139, 0.3028) == KATANA_LINKS_M
    assert large.links == (0.2015, 0.19, 0.191, 0.3028)
    assert small.space.joint_low == JOINT_LOW == (-3.025528, -0.135228, -2.221804, -2.033309)
    assert small.space.joint_high == JOINT_HIGH == (2.891097, 2.168572, 2.054223, 1.876133)
    assert large.space.joint_low == (-3.05, -0.135228, -2.221804, -2.033309)
    assert large.space.joint_high == (2.891097, 2.20, 2.054223, 1.876133)
    assert VARIANTS[300].speed_limits == VARIANTS[400].speed_limits == (
        2.208932, 1.190799, 1.190799, 2.208932)
    # Stretched forward, the 400 reaches 52 mm further; a tool keeps the variant.
    np.testing.assert_allclose(large.forward(np.zeros(4)) - small.forward(np.zeros(4)),
                               [0.052, 0.0, 0.0], atol=1e-12)
    assert large.with_tool(0.15).variant is large.variant
    assert large.with_tool(0.15).reach_m == pytest.approx(0.19 + 0.191 + 0.3028 + 0.15)
    assert workspace_box(variant=400)[1][0] == pytest.approx(0.19 + 0.191 + 0.3028 + 0.16)
    assert katana_space(variant=400) == large.space


#: The two Katanas' geometries and two others (shoulder height, upper arm, forearm, hand; m).
GEOMETRIES = [KATANA_LINKS_M, VARIANTS[400].links, (0.30, 0.30, 0.25, 0.15),
              (0.10, 0.15, 0.20, 0.40)]


@pytest.mark.parametrize('variant', [300, 400])
@pytest.mark.parametrize('links', GEOMETRIES)
@pytest.mark.parametrize('tool_length', [0.0, DEFAULT_TOOL_LENGTH_M])
def test_jacobian_matches_finite_differences_of_forward_kinematics(tool_length, links, variant):
    arm = KatanaArm(tool_length=tool_length, sensor_box=workspace_box(links=links), links=links,
                    variant=variant)
    theta = random_postures(500, variant=variant)
    jac = arm.jacobian(theta)
    eps = 1e-6
    numeric = np.stack([(arm.forward(theta + eps * e) - arm.forward(theta - eps * e)) / (2 * eps)
                        for e in np.eye(4)], axis=-1)
    # Central differences of step 1e-6 rad on a hand within 1 m: truncation ~1e-13 m/rad,
    # rounding ~1e-16 / 1e-6 = 1e-10 m/rad.
    np.testing.assert_allclose(jac, numeric, rtol=0, atol=1e-8)
    # The wrist pitch's column is minus the hand segment's turn: down for a positive angle.
    straight = arm.jacobian(np.zeros(4))
    np.testing.assert_allclose(straight[:, 3], [0.0, 0.0, -arm.lengths[2]], atol=1e-12)
    np.testing.assert_allclose(straight[:, 2], [0.0, 0.0, arm.lengths[1:].sum()], atol=1e-12)


def test_forward_and_jacobian_are_vectorised_over_leading_axes():
    arm = KatanaArm()
    theta = random_postures(24).reshape(2, 3, 4, 4)
    x = arm.forward(theta)
    jac = arm.jacobian(theta)
    assert x.shape == (2, 3, 4, 3)
    assert jac.shape == (2, 3, 4, 3, 4)
    np.testing.assert_allclose(x[1, 2, 3], arm.forward(theta[1, 2, 3]), atol=1e-15)
    np.testing.assert_allclose(jac[0, 1, 2], arm.jacobian(theta[0, 1, 2]), atol=1e-15)
    with pytest.raises(ValueError, match='theta'):
        arm.forward(np.zeros(3))


@pytest.mark.parametrize('variant', [300, 400])
@pytest.mark.parametrize('links', GEOMETRIES)
def test_sensor_box_holds_the_workspace_with_and_without_tool(links, variant):
    arm = KatanaArm(links=links, variant=variant)
    tool = arm.with_tool(DEFAULT_TOOL_LENGTH_M)
    assert tool.space == arm.space
    low, high = np.array(arm.space.sensor_low), np.array(arm.space.sensor_high)
    limits = zip(arm.space.joint_low, arm.space.joint_high)
    corners = np.array(np.meshgrid(*limits, indexing='ij')).reshape(4, -1).T
    theta = np.concatenate([random_postures(20000, seed=1, variant=variant), corners])
    for body in (arm, tool):
        x = body.forward(theta)
        assert np.all(x >= low) and np.all(x <= high)
    # The bound is not loose by more than its margin plus a few centimetres.
    x = tool.forward(random_postures(20000, seed=2, variant=variant))
    assert np.all(x.max(axis=0) > high - 0.06)
    assert np.all(x.min(axis=0) < low + 0.06)


def test_an_arm_whose_tool_leaves_the_sensor_box_is_refused():
    with pytest.raises(ConfigError, match='tool_length'):
        KatanaArm(tool_length=0.4)
    box = workspace_box(0.4)
    assert KatanaArm(tool_length=0.4, sensor_box=box).with_tool(0.0).space.sensor_low == box[0]
    with pytest.raises(ConfigError, match='tool_length'):
        KatanaArm(tool_length=-0.1)


def test_another_geometry_moves_the_shoulder_and_lengthens_the_reach():
    links = GEOMETRIES[2]
    arm = KatanaArm(links=links)
    assert arm.shoulder_m == (0.0, 0.0, 0.30) and arm.reach_m == pytest.approx(0.70)
    straight_up = np.array([0.0, np.pi / 2, 0.0, 0.0])
    np.testing.assert_allclose(arm.forward(straight_up), [0.0, 0.0, 1.0], atol=1e-12)
    with pytest.raises(ConfigError, match='forearm_m'):
        KatanaArm(links=(0.2, 0.2, 0.0, 0.3))


def test_step_clamps_commands_to_the_joint_limits():
    arm = KatanaArm()
    theta = np.array(JOINT_HIGH) - 0.004
    after = arm.step(theta, [1, 1, 1, 1])
    np.testing.assert_allclose(after, JOINT_HIGH)
    after = arm.step(np.array(JOINT_LOW), [-1, 0.5, np.nan, 1])
    np.testing.assert_allclose(after, np.array(JOINT_LOW) + [0, 0.005, 0, 0.01])


@pytest.mark.parametrize('variant', [300, 400])
@pytest.mark.parametrize('links', GEOMETRIES)
@pytest.mark.parametrize('tool_length', [0.0, DEFAULT_TOOL_LENGTH_M])
def test_inverse_kinematics_finds_postures_within_limits_that_reach_the_point(
        tool_length, links, variant):
    arm = KatanaArm(tool_length=tool_length, sensor_box=workspace_box(links=links), links=links,
                    variant=variant)
    x = arm.forward(random_postures(100, seed=3, variant=variant))
    theta, ok = arm.inverse(x)
    assert ok.all()
    assert np.all(theta >= arm.space.joint_low) and np.all(theta <= arm.space.joint_high)
    np.testing.assert_allclose(arm.forward(theta), x, rtol=0, atol=1e-9)


def test_inverse_kinematics_returns_the_posture_itself_near_it():
    # Searching near a posture on the grid of hand orientations gives that posture back:
    # the inverse solves each joint in the forward model's own sign, the wrist's included.
    arm = KatanaArm()
    grid = 2 * np.pi / 720
    theta = np.array([0.4, 0.9, -0.6, 0.0])
    theta[3] = theta[1] + theta[2] - grid * 7  # phi4 = 7 grid steps, on the grid
    found, ok = arm.inverse(arm.forward(theta), near=theta)
    assert ok
    np.testing.assert_allclose(found, theta, rtol=0, atol=1e-9)


def test_inverse_kinematics_reports_points_out_of_reach():
    arm = KatanaArm()
    beyond = [arm.reach_m + 0.01, 0.0, SHOULDER_HEIGHT_M]
    theta, ok = arm.inverse(beyond)
    assert not ok and np.all(np.isnan(theta))
    # With the tool, the hand cannot come within L3 + tool - (L1 + L2) = 0.124 m of the
    # shoulder; folded back (elbow up 1.6 rad, wrist up 2 rad) the bare hand is 0.086 m away.
    tool = arm.with_tool(DEFAULT_TOOL_LENGTH_M)
    near_shoulder = arm.forward([0.0, 0.8, 1.6, -2.0])
    assert np.linalg.norm(near_shoulder - SHOULDER_M) < 0.09
    assert arm.inverse(near_shoulder)[1]
    assert not tool.inverse(near_shoulder)[1]
