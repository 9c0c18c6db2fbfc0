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
``arm_sim`` with ``backend: pybullet``, as a real process over DDS (loopback, own domain).

It must obey the limits and the watchdog like the kinematic backend, film the
scene on the standard camera topics and put the ball where it is told.
"""

from katana_sm.core.driver import ArmDriver
from katana_sm.core.katana import JOINT_HIGH, JOINT_LOW, KatanaArm, SPEED_LIMITS_RAD_S
from katana_sm.sim.arms import KinematicArm, PybulletArm
from katana_sm.vision.image import image_array
import numpy as np
import pytest
from vision_nodes_support import (float_array, JOINTS, loopback_domain, NodeProcess, point,
                                  Probe, stamp_ns, statuses, xyz)

pybullet = pytest.importorskip('pybullet')
cv2 = pytest.importorskip('cv2')
pytestmark = pytest.mark.timeout(120)

LOW, HIGH, SPEED = (np.array(v) for v in (JOINT_LOW, JOINT_HIGH, SPEED_LIMITS_RAD_S))
MID = 0.5 * (LOW + HIGH)
#: Physics is not the driver's exact integration: pybullet's solver and the brake
#: before a limit leave this much (rad, and a share of the speed limits).
LIMIT_TOL_RAD = 2e-3
SPEED_TOL = 1.01


@pytest.fixture
def start_node(tmp_path):
    started = []

    def start(module, **kwargs):
        log = tmp_path / f'{module.rpartition(".")[2]}-{len(started)}.log'
        started.append(NodeProcess(module, log, **kwargs))
        return started[-1]

    yield start
    for node in started:
        node.stop()


@pytest.fixture
def probe():
    with loopback_domain():
        node = Probe()
        try:
            yield node
        finally:
            node.close()


def lockstep_arm(start_node, probe, **parameters):
    """Start a lock-step pybullet arm in /arm; return the node, its states, a publisher."""
    params = {'backend': 'pybullet', 'mode': 'lockstep', 'rate_hz': 100.0,
              'camera_rate_hz': 1.0}
    params.update(parameters)
    node = start_node('katana_sm.nodes.arm_sim', namespace='/arm', parameters=params)
    states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states')
    assert probe.spin_until(lambda: states, 30.0), node.log()
    return node, states


def drive(probe, pub, states, command, steps):
    """Send ``command`` ``steps`` times, each once the previous one was answered."""
    for _ in range(steps):
        count = len(states)
        pub.publish(float_array(probe, command))
        assert probe.spin_until(lambda: len(states) > count, 10.0)


def test_the_pybullet_backend_steps_like_the_kinematic_one_on_the_same_driver_commands():
    # The same driver commands: the physical arm ends within a few mrad of the exact
    # integration (it lags by the acceleration limit, then catches up).
    kinematic = KinematicArm(ArmDriver(LOW, HIGH, SPEED, 0.5, MID))
    physical = PybulletArm(ArmDriver(LOW, HIGH, SPEED, 0.5, MID), dt=0.01, substeps=2)
    try:
        for k, velocity in enumerate(([0.8, -0.5, 0.6, -1.0], [0.0, 0.7, -0.7, 0.4])):
            for j in range(60):
                now = 0.6 * k + 0.01 * j
                for arm in (kinematic, physical):
                    arm.driver.command_velocity(velocity, now)
                    arm.update(now, 0.01)
            for _ in range(10):  # let the physical arm come to rest
                physical.driver.command_velocity(np.zeros(4), now)
                physical.update(now, 0.01)
        assert np.allclose(physical.positions(), kinematic.positions(), atol=5e-3)
        assert np.allclose(physical.hand(), kinematic.hand(), atol=5e-3)
    finally:
        physical.close()


@pytest.mark.rclpy
def test_pybullet_arm_sim_stays_within_joint_and_speed_limits_when_pushed_past_them(
        start_node, probe):
    node, states = lockstep_arm(start_node, probe)
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_velocity_controller/commands')
    assert probe.wait_matched(pub)
    first = states[0]
    assert tuple(first.name) == JOINTS
    np.testing.assert_allclose(first.position, MID, atol=LIMIT_TOL_RAD)
    # Far beyond every speed limit, up then down: 2 s up and 3.8 s down reach every limit.
    start = len(states)
    for sign, steps in ((1.0, 200), (-1.0, 380)):
        drive(probe, pub, states, sign * np.array([9.0, 9.0, 9.0, 9.0]), steps)
        end = np.array(states[-1].position)
        np.testing.assert_allclose(end, HIGH if sign > 0 else LOW, atol=LIMIT_TOL_RAD)
    positions = np.array([s.position for s in states[start:]])
    velocities = np.array([s.velocity for s in states[start:]])
    assert np.all(positions >= LOW - LIMIT_TOL_RAD) and np.all(positions <= HIGH + LIMIT_TOL_RAD)
    fastest = np.abs(velocities).max(axis=0)
    assert np.all(fastest <= SPEED * SPEED_TOL), fastest
    # ... and it did go at its speed limits on the way.
    assert np.all(fastest >= 0.95 * SPEED), fastest
    assert node.alive()


@pytest.mark.rclpy
def test_pybullet_arm_sim_clamps_position_commands_to_the_joint_limits(start_node, probe):
    node, states = lockstep_arm(start_node, probe)
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_position_controller/commands')
    assert probe.wait_matched(pub)
    asked = np.array([10.0, -10.0, 0.5, -0.4])
    drive(probe, pub, states, asked, 200)
    np.testing.assert_allclose(states[-1].position, np.clip(asked, LOW, HIGH),
                               atol=LIMIT_TOL_RAD)
    assert np.abs(np.array([s.velocity for s in states])).max(axis=0)[0] <= SPEED[0] * SPEED_TOL


@pytest.mark.rclpy
def test_pybullet_arm_sim_stops_when_no_command_comes_within_the_watchdog_time(
        start_node, probe):
    node = start_node('katana_sm.nodes.arm_sim', namespace='/arm', parameters={
        'backend': 'pybullet', 'mode': 'realtime', 'rate_hz': 100.0, 'watchdog_s': 0.3,
        'camera_rate_hz': 1.0})
    states = probe.listen('sensor_msgs/msg/JointState', '/arm/joint_states', depth=1000)
    diagnostics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/arm/diagnostics')
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_velocity_controller/commands')
    assert probe.spin_until(lambda: states, 30.0), node.log()
    assert probe.wait_matched(pub)
    before = np.array(states[-1].position)
    for _ in range(10):  # 0.5 s of commands at 20 Hz
        pub.publish(float_array(probe, [0.4, 0.3, -0.3, 0.0]))
        probe.spin_for(0.05)
    moving = np.array(states[-1].velocity)
    assert moving[0] > 0.3 and moving[1] > 0.2, moving
    # Silence: within the watchdog time (plus the deceleration) the arm stands still.
    probe.spin_for(1.5)
    still = np.array([s.position for s in states[-20:]])
    assert np.ptp(still, axis=0).max() < 1e-3, np.ptp(still, axis=0)
    assert np.abs(np.array(states[-1].velocity)).max() < 0.02
    travelled = np.array(states[-1].position) - before
    # It moved for about 0.5 s plus at most the 0.3 s watchdog at 0.4 rad/s: not further.
    assert 0.1 < travelled[0] < 0.4 * (0.5 + 0.3) + 0.05, travelled
    assert probe.spin_until(lambda: diagnostics and statuses(diagnostics[-1])['arm_sim'][
        'stopped_by_watchdog'] == 'True', 5.0)
    # A new command moves it again.
    for _ in range(6):
        pub.publish(float_array(probe, [-0.4, 0.0, 0.0, 0.0]))
        probe.spin_for(0.05)
    assert states[-1].velocity[0] < -0.3
    assert node.alive()


@pytest.mark.rclpy
def test_pybullet_arm_sim_films_the_scene_with_the_ball_at_the_target_and_adds_the_tool(
        start_node, probe):
    from katana_sm.sim.world import PybulletKatana
    from katana_sm.vision.evaluation import tracker_for

    node, states = lockstep_arm(start_node, probe, camera_rate_hz=100.0, publish_hand=True)
    colour = probe.listen('sensor_msgs/msg/Image', '/camera/image_raw', depth=50)
    depth = probe.listen('sensor_msgs/msg/Image', '/camera/depth/image_raw', depth=50)
    infos = probe.listen('sensor_msgs/msg/CameraInfo', '/camera/camera_info', depth=50)
    hands = probe.listen('geometry_msgs/msg/PointStamped', '/arm/hand_position')
    pub = probe.publisher('std_msgs/msg/Float64MultiArray',
                          '/arm/forward_velocity_controller/commands')
    ball_pub = probe.publisher('geometry_msgs/msg/PointStamped', '/target_position')
    phase_pub = probe.publisher('std_msgs/msg/String', '/experiment/phase')
    assert probe.wait_matched(pub) and probe.wait_matched(ball_pub)
    assert probe.wait_matched(phase_pub)
    target = KatanaArm().forward(MID + np.array([0.4, 0.2, -0.3, 0.2]))
    ball_pub.publish(point(probe, target, 0))
    probe.spin_for(0.3)
    drive(probe, pub, states, [0.2, 0.0, 0.0, 0.0], 3)
    assert probe.spin_until(lambda: colour and depth and infos and len({stamp_ns(
        m[-1].header) for m in (colour, depth, infos, states)}) == 1, 10.0)
    image, encoding = image_array(colour[-1].height, colour[-1].width, colour[-1].encoding,
                                  colour[-1].step, colour[-1].data)
    frame = depth[-1]
    metres, depth_encoding = image_array(frame.height, frame.width, frame.encoding, frame.step,
                                         frame.data)
    assert (encoding, depth_encoding) == ('rgb8', '32FC1') and image.shape == (240, 320, 3)
    assert stamp_ns(frame.header) == stamp_ns(colour[-1].header)
    assert (infos[-1].width, infos[-1].height) == (320, 240)
    assert np.isfinite(metres).mean() > 0.5  # the floor fills most of the view
    # The frame shows the ball where it was sent and the hand where the arm says.
    with PybulletKatana() as reference:
        tracker = tracker_for(reference)
    seen = tracker.track(image, metres, camera_matrix=list(infos[-1].k))
    assert seen['target'].seen and np.linalg.norm(seen['target'].position - target) < 3e-3
    assert seen['hand'].seen
    assert np.linalg.norm(seen['hand'].position - np.array(xyz(hands[-1]))) < 3e-3
    # The tool phase lengthens the last segment: the hand moves out by the tool.
    hand_before = np.array(xyz(hands[-1]))
    count = len(hands)
    phase_pub.publish(probe.message('std_msgs/msg/String', data='tool'))

    def moved_now():
        return np.linalg.norm(np.array(xyz(hands[-1])) - hand_before)

    # A hand sent before the arm took the phase may still arrive: wait for one that moved.
    probe.spin_until(lambda: len(hands) > count and moved_now() > 1e-6, 10.0)
    moved = moved_now()
    assert abs(moved - 0.15) < 2e-3, moved
    assert node.alive()
