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
Interoperation both ways: our rclpy nodes (Fast DDS) and an independent Cyclone DDS peer.

A lab's robot often runs rmw_cyclonedds_cpp while a laptop runs Fast DDS. Here a plain
``cyclonedds`` participant (:mod:`cyclone_peer`, no ROS) plays a controller for our
``arm_sim`` and an arm for our ``dsm_controller``: joint states and commands cross in
both directions, by the ROS 2 wire conventions alone (``rt/`` topics, ``dds_`` type
names, XCDR1). Nothing matches if any of them differs.
"""

import time

from cyclone_peer import CyclonePeer, Float64MultiArray, JointState, PointStamped, stamp
from cyclone_peer import String, type_hash
from nodes_support import JOINTS
import pytest

pytestmark = [pytest.mark.rclpy, pytest.mark.timeout(120)]

MID = [-0.067, 1.0167, -0.0838, -0.0786]


@pytest.fixture
def peer(loopback_node_domain):
    peer = CyclonePeer()
    yield peer
    peer.close()


def take_until(reader, predicate, timeout_s, into):
    """Take samples into ``into`` until ``predicate(into)`` or the timeout; return it."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not predicate(into):
        into.extend(reader.take(N=1000))
        time.sleep(0.01)
    return predicate(into)


def test_a_cyclone_controller_drives_our_arm_and_reads_its_joint_states(start_node, peer):
    from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
    from cyclonedds.qos import Policy

    watchdog_s = 0.3
    arm = start_node('katana_sm.nodes.arm_sim', namespace='/mixed', parameters={
        'mode': 'realtime', 'rate_hz': 100.0, 'watchdog_s': watchdog_s})
    states = peer.reader('/mixed/joint_states', JointState, depth=1000)
    commands = peer.writer('/mixed/forward_velocity_controller/commands', Float64MultiArray)
    seen = []
    assert take_until(states, bool, 30.0, seen), arm.log()
    assert list(seen[-1].name) == list(JOINTS)
    # What our rclpy writer tells a Cyclone participant: the ROS 2 type name and hash.
    publications = BuiltinDataReader(peer.participant, BuiltinTopicDcpsPublication)
    ours = [s for s in publications.read(N=1000) if s.topic_name == 'rt/mixed/joint_states']
    assert ours and ours[0].type_name == 'sensor_msgs::msg::dds_::JointState_'
    assert f'typehash={type_hash(JointState)};'.encode() in bytes(
        ours[0].qos[Policy.Userdata].data)
    assert peer.wait_matched(commands), arm.log()
    speed, drive_s = 0.2, 1.0
    before = list(seen[-1].position)
    end = time.monotonic() + drive_s
    while time.monotonic() < end:
        commands.write(Float64MultiArray(data=[speed, 0.0, 0.0, 0.0]))
        seen.extend(states.take(N=1000))
        time.sleep(0.02)
    # Past the watchdog, the arm stands still: the last states all say so.
    time.sleep(watchdog_s + 0.5)
    seen.extend(states.take(N=1000))
    after = list(seen[-1].position)
    assert seen[-1].velocity[0] == 0.0
    moved = after[0] - before[0]
    # Driven for drive_s at most plus the watchdog time after the last command.
    assert speed * (drive_s - 0.2) <= moved <= speed * (drive_s + watchdog_s + 0.1), moved
    assert after[1:] == pytest.approx(before[1:], abs=1e-12)
    assert any(s.velocity[0] == pytest.approx(speed, abs=1e-12) for s in seen)


def test_our_controller_drives_a_cyclone_arm(start_node, peer):
    ctrl = start_node('katana_sm.nodes.controller:dsm_controller', namespace='/mixed', parameters={
        'mode': 'realtime', 'controller.input_timeout_s': 5.0})
    commands = peer.reader('/mixed/forward_velocity_controller/commands', Float64MultiArray)
    states = peer.writer('/mixed/joint_states', JointState)
    hands = peer.writer('/mixed/hand_position', PointStamped)
    babble = peer.writer('/mixed/babble_commands', Float64MultiArray)
    phase = peer.writer('/experiment/phase', String)
    for writer in (states, hands, babble, phase):
        assert peer.wait_matched(writer), ctrl.log()
    phase.write(String(data='babble'))
    received = []
    t = time.time()
    # One babbling command and a posture with its own hand: the controller's cycle runs
    # and forwards the command to the arm, as velocities.
    for _ in range(50):
        babble.write(Float64MultiArray(data=[1.0, 0.0, 0.0, 0.0]))
        state = JointState(name=list(JOINTS), position=list(MID))
        stamp(state.header, t)
        hand = PointStamped()
        stamp(hand.header, t)
        hand.header.frame_id = 'base_link'
        hand.point.x, hand.point.z = 0.3, 0.4
        states.write(state)
        hands.write(hand)
        if take_until(commands, lambda got: any(m.data[0] > 0 for m in got), 0.2, received):
            break
        t += 0.01
    moving = [list(m.data) for m in received if m.data[0] > 0]
    assert moving, ctrl.log()
    assert len(moving[0]) == 4 and moving[0][1:] == [0.0, 0.0, 0.0]
    # Within the Katana's speed limit of the pan joint (2.21 rad/s), as the controller
    # clamps every command.
    assert 0.0 < moving[0][0] <= 2.21
