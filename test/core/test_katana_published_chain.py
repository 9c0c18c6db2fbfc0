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
Our Katana is the published one, joint for joint.

The published descriptions' joint chain is written out here as homogeneous transforms,
from the numbers of the two files (facts: origins, rpy, axes, lengths, limits):

- Katana 300 6M180: ``katana_description/urdf/katana_300_6m180.urdf.xacro`` of
  uos/katana_driver (where our joint names and limits come from);
- Katana 400 6M180: ``description/katana_description/urdf/katana_400_6m180.urdf.xacro``
  of Idealize-2/katana_driver_ros2 (the public ROS 2 stack).

Both chains go ``katana_base_link`` -> ``katana_motor1_pan_joint`` ..
``katana_motor5_wrist_roll_joint`` -> ``katana_gripper_tool_frame`` (the frame the
descriptions call the tool's, "the position used in IK"); the two files differ in
``link3_length`` and in two limits only. Our hand is that frame's origin.
"""

import math

from katana_sm.core.katana import KatanaArm, VARIANTS
import numpy as np
import pytest

PI = math.pi
#: Lengths of the descriptions (m): base_height, link2 .. link5 (link4 + link5 is the
#: wrist-pitch axis to the tool frame).
LENGTHS = {300: (0.2015, 0.19, 0.139, 0.1523, 0.1505),
           400: (0.2015, 0.19, 0.191, 0.1523, 0.1505)}
#: Joint limits of the descriptions (rad), pan .. wrist pitch, and the wrist roll's.
LIMITS = {300: ((-3.025528, 2.891097), (-0.135228, 2.168572), (-2.221804, 2.054223),
                (-2.033309, 1.876133), (-2.993240, 2.870985)),
          400: ((-3.05, 2.891097), (-0.135228, 2.20), (-2.221804, 2.054223),
                (-2.033309, 1.876133), (-2.993240, 2.870985))}
#: Speed limits of the descriptions (rad/s), pan .. wrist pitch, the same in both.
VELOCITIES = (2.208932, 1.190799, 1.190799, 2.208932)


def rotation(axis, angle):
    """A 4x4 rotation about a unit axis (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return out


def origin(xyz, rpy):
    """A URDF ``<origin>``: translation, then fixed-axis roll, pitch, yaw (Rz Ry Rx)."""
    roll, pitch, yaw = rpy
    out = rotation((0, 0, 1), yaw) @ rotation((0, 1, 0), pitch) @ rotation((1, 0, 0), roll)
    out[:3, 3] = xyz
    return out


def published_chain(variant, q, tool_length=0.0):
    """
    Return ``katana_base_link`` -> tool frame (4x4) at joints ``q`` (5,), as published.

    A tool extends the hand along the tool frame's x axis (the axis pointing out of the
    gripper), which is how our model lengthens its last segment.
    """
    base_height, link2, link3, link4, link5 = LENGTHS[variant]
    z_axis = (0.0, 0.0, 1.0)
    joints = [  # (origin xyz, origin rpy, joint angle about its z axis)
        ((0.0, 0.0, base_height), (0.0, 0.0, 0.0), q[0]),        # katana_motor1_pan_joint
        ((0.0, 0.0, 0.0), (PI / 2, 0.0, 0.0), q[1]),             # katana_motor2_lift_joint
        ((link2, 0.0, 0.0), (0.0, 0.0, 0.0), q[2]),              # katana_motor3_lift_joint
        ((link3, 0.0, 0.0), (PI, 0.0, 0.0), q[3]),               # katana_motor4_lift_joint
        ((link4, 0.0, 0.0), (PI / 2, 0.0, -PI / 2), q[4]),       # katana_motor5_wrist_roll
    ]
    frame = np.eye(4)
    for xyz, rpy, angle in joints:
        frame = frame @ origin(xyz, rpy) @ rotation(z_axis, angle)
    # katana_gripper_tool_frame_joint (fixed), then the tool along the frame's x axis.
    frame = frame @ origin((0.0, 0.0, -link5), (0.0, PI / 2, 0.0))
    return frame @ origin((tool_length, 0.0, 0.0), (0.0, 0.0, 0.0))


def random_postures(variant, n, seed):
    low, high = np.array(LIMITS[variant]).T
    return np.random.default_rng(seed).uniform(low, high, (n, 5))


@pytest.mark.parametrize('tool_length', [0.0, 0.15])
@pytest.mark.parametrize('variant', [300, 400])
def test_forward_kinematics_is_the_published_joint_chain(variant, tool_length):
    # The chain has no offset out of the arm's plane nor any other our planar model
    # leaves out, and the wrist roll turns the hand about the axis the tool frame lies
    # on: the two agree to rounding (~1e-16 m per operation on a ~1 m arm).
    arm = KatanaArm(tool_length, variant=variant)
    postures = random_postures(variant, 300, seed=int(variant) + int(100 * tool_length))
    published = np.array([published_chain(variant, q, tool_length)[:3, 3] for q in postures])
    np.testing.assert_allclose(arm.forward(postures[:, :4]), published, rtol=0, atol=1e-12)


@pytest.mark.parametrize('variant', [300, 400])
def test_our_limits_are_the_published_ones_in_the_published_sign(variant):
    arm = KatanaArm(variant=variant)
    low, high = np.array(LIMITS[variant][:4]).T
    assert arm.space.joint_low == tuple(low) and arm.space.joint_high == tuple(high)
    assert VARIANTS[variant].wrist_roll_limits == LIMITS[variant][4]
    assert VARIANTS[variant].speed_limits == VELOCITIES
    base_height, link2, link3, link4, link5 = LENGTHS[variant]
    np.testing.assert_allclose(arm.links, [base_height, link2, link3, link4 + link5], rtol=0,
                               atol=1e-15)


@pytest.mark.parametrize('variant', [300, 400])
def test_the_zero_posture_and_each_joint_s_sense_agree_with_the_published_chain(variant):
    # At zero the published arm is stretched forward, the tool frame at the shoulder's
    # height; the pan turns it to the left (+y), the shoulder and the elbow lift the hand
    # (+z) and the wrist pitch lowers it, as ours do.
    arm = KatanaArm(variant=variant)
    zero = published_chain(variant, np.zeros(5))[:3, 3]
    np.testing.assert_allclose(zero, [sum(arm.links[1:]), 0.0, arm.links[0]], rtol=0,
                               atol=1e-12)
    for joint, sense in ((0, (0, 1, 0)), (1, (0, 0, 1)), (2, (0, 0, 1)), (3, (0, 0, -1))):
        q = np.zeros(5)
        q[joint] = 1e-3
        moved = published_chain(variant, q)[:3, 3] - zero
        assert np.dot(moved, sense) > 0.999 * np.linalg.norm(moved) > 0, joint
        np.testing.assert_allclose(arm.forward(q[:4]) - arm.forward(np.zeros(4)), moved,
                                   rtol=0, atol=1e-12)


def test_the_issue_s_posture_lands_where_the_published_chain_puts_it():
    # Issue 18 item 5, on the 400: the chain written out by hand puts the tool frame at
    # (0.036, 0.011, 0.836) m at (0.3, 1.0, 0.4, -0.5, 0); the model with the wrist pitch
    # turned the other way said (0.309, 0.096, 0.787). Both to the issue's 1 mm.
    q = np.array([0.3, 1.0, 0.4, -0.5, 0.0])
    arm = KatanaArm(variant=400)
    np.testing.assert_allclose(published_chain(400, q)[:3, 3], [0.036, 0.011, 0.836],
                               rtol=0, atol=5e-4)
    np.testing.assert_allclose(arm.forward(q[:4]), [0.036, 0.011, 0.836], rtol=0, atol=5e-4)
    flipped = q[:4] * [1, 1, 1, -1]
    np.testing.assert_allclose(arm.forward(flipped), [0.309, 0.096, 0.787], rtol=0, atol=5e-4)
