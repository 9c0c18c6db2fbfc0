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
The ``tracker`` node as a real process over DDS (loopback, own domain).

Frames rendered here by pybullet are published on the standard camera topics
as a camera driver would; the node must publish what it sees, stamped like the
image, and nothing for what it does not see. The last test closes the loop: a
pybullet arm, the tracker and a DSM controller that learns and reaches with
the hand seen through the camera.
"""

import numpy as np
import pytest
from vision_nodes_support import (loopback_domain, NodeProcess, point, Probe, set_stamp,
                                  stamp_ns, statuses, xyz)

pybullet = pytest.importorskip('pybullet')
cv2 = pytest.importorskip('cv2')
pytestmark = [pytest.mark.rclpy, pytest.mark.timeout(120)]

CAMERA = '/camera/'


@pytest.fixture(scope='module')
def world():
    from katana_sm.sim.world import PybulletKatana
    with PybulletKatana() as w:
        yield w


@pytest.fixture(scope='module')
def probe():
    with loopback_domain():
        node = Probe('tracker_probe')
        try:
            yield node
        finally:
            node.close()


@pytest.fixture(scope='module')
def tracker(tmp_path_factory, probe):
    """One tracker node in /cam for the frame tests, and the probe's ends of its topics."""
    log = tmp_path_factory.mktemp('tracker') / 'tracker.log'
    node = NodeProcess('katana_sm.nodes.tracker', log, namespace='/cam',
                       parameters={'image_qos': 'reliable', 'diagnostics_period_s': 0.5})
    ends = {
        'colour': probe.publisher('sensor_msgs/msg/Image', CAMERA + 'image_raw'),
        'depth': probe.publisher('sensor_msgs/msg/Image', CAMERA + 'depth/image_raw'),
        'info': probe.publisher('sensor_msgs/msg/CameraInfo', CAMERA + 'camera_info'),
        'hand': probe.listen('geometry_msgs/msg/PointStamped', '/cam/hand_position'),
        'target': probe.listen('geometry_msgs/msg/PointStamped', '/target_position'),
        'diagnostics': probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/cam/diagnostics'),
        'node': node}
    for key in ('colour', 'depth', 'info'):
        assert probe.wait_matched(ends[key]), node.log()
    yield ends
    node.stop()


def scene(world, posture, ball):
    """Render the arm at ``posture`` and the ball at ``ball``; return frame and truth."""
    world.reset(posture)
    world.place_ball(ball)
    rgb, depth, segmentation = world.render(segmentation=True)
    return {'rgb': rgb, 'depth': depth, 'hand': world.tcp_position(),
            'ball': world.ball_position(),
            'visible': {k: world.visible_fraction(segmentation, k) for k in ('hand', 'target')}}


def image_msg(probe, array, encoding, ns):
    from katana_sm.vision.image import image_payload
    height, width, step, data = image_payload(array, encoding)
    msg = probe.message('sensor_msgs/msg/Image', height=height, width=width,
                        encoding=encoding, is_bigendian=0, step=step, data=data)
    set_stamp(msg.header, ns)
    msg.header.frame_id = 'camera_color_optical_frame'
    return msg


def info_msg(probe, world, ns):
    info = world.camera_info()
    msg = probe.message('sensor_msgs/msg/CameraInfo', height=info['height'],
                        width=info['width'], distortion_model=info['distortion_model'],
                        d=info['d'], k=info['k'], r=info['r'], p=info['p'])
    set_stamp(msg.header, ns)
    return msg


def publish_frame(probe, tracker, world, frame, ns, colour='rgb8', depth='32FC1'):
    rgb, metres = frame['rgb'], frame['depth']
    if colour == 'bgr8':
        rgb = np.ascontiguousarray(rgb[:, :, ::-1])
    if depth == '16UC1':
        finite = np.isfinite(metres)
        metres = np.where(finite, np.round(1000.0 * np.where(finite, metres, 0.0)),
                          0).clip(0, 65535).astype(np.uint16)
    tracker['info'].publish(info_msg(probe, world, ns))
    tracker['colour'].publish(image_msg(probe, rgb, colour, ns))
    tracker['depth'].publish(image_msg(probe, metres, depth, ns))


def stamped(messages, ns):
    return [m for m in messages if stamp_ns(m.header) == ns]


def wait_processed(probe, tracker, ns, timeout_s=10.0):
    """Spin until the node has answered the frame ``ns`` (a point or a diagnostic)."""
    def answered():
        return stamped(tracker['hand'], ns) or any(
            str(ns) == v.get('stamp_ns') for m in tracker['diagnostics']
            for v in statuses(m).values())
    return probe.spin_until(answered, timeout_s)


MID = np.array([-0.0672, 1.0167, -0.0838, -0.0786])
POSTURE = MID + np.array([0.3, 0.1, -0.4, 0.2])
BALL = (0.35, 0.15, 0.12)


def test_tracker_node_publishes_the_hand_and_the_ball_in_the_base_frame_stamped_like_the_image(
        world, probe, tracker):
    frame = scene(world, POSTURE, BALL)
    assert min(frame['visible'].values()) > 0.99
    ns = 1_000_000_000
    publish_frame(probe, tracker, world, frame, ns)
    assert probe.spin_until(lambda: stamped(tracker['hand'], ns) and
                            stamped(tracker['target'], ns), 10.0), tracker['node'].log()
    hand, ball = stamped(tracker['hand'], ns)[0], stamped(tracker['target'], ns)[0]
    assert hand.header.frame_id == ball.header.frame_id == 'base_link'
    assert np.linalg.norm(np.array(xyz(hand)) - frame['hand']) < 2e-3
    assert np.linalg.norm(np.array(xyz(ball)) - frame['ball']) < 2e-3


def test_tracker_node_reads_bgr8_colour_and_16uc1_millimetre_depth(world, probe, tracker):
    frame = scene(world, MID + np.array([-0.5, 0.3, 0.2, -0.3]), (0.3, -0.25, 0.2))
    assert min(frame['visible'].values()) > 0.99
    ns = 2_000_000_000
    publish_frame(probe, tracker, world, frame, ns, colour='bgr8', depth='16UC1')
    assert probe.spin_until(lambda: stamped(tracker['hand'], ns) and
                            stamped(tracker['target'], ns), 10.0), tracker['node'].log()
    # Millimetre depth quantisation costs a little accuracy, not the detection.
    assert np.linalg.norm(np.array(xyz(stamped(tracker['hand'], ns)[0])) - frame['hand']) < 3e-3
    assert np.linalg.norm(np.array(xyz(stamped(tracker['target'], ns)[0])) -
                          frame['ball']) < 3e-3


def test_an_object_out_of_view_is_not_published_and_diagnostics_say_why(world, probe, tracker):
    frame = scene(world, POSTURE, (0.0, 0.0, -3.0))  # the ball under the floor
    ns = 3_000_000_000
    publish_frame(probe, tracker, world, frame, ns)
    assert wait_processed(probe, tracker, ns) and probe.spin_until(
        lambda: stamped(tracker['hand'], ns), 5.0)
    probe.spin_for(0.3)
    assert not stamped(tracker['target'], ns)
    reports = [statuses(m) for m in tracker['diagnostics']
               if any(v.get('stamp_ns') == str(ns) for v in statuses(m).values())]
    assert reports and reports[0]['tracker/target']['reason'] == 'not_found'
    assert 'tracker/hand' not in reports[0]
    # The periodic summary counts it.
    assert probe.spin_until(lambda: any(
        'tracker' in statuses(m) and int(statuses(m)['tracker'].get('target.not_found', 0)) >= 1
        for m in tracker['diagnostics']), 5.0)


def test_a_partly_hidden_ball_is_not_published_but_the_hand_in_front_of_it_is(
        world, probe, tracker):
    # Put the ball just behind the hand marker as the camera sees it, a little aside:
    # the marker hides part of it.
    world.reset(POSTURE)
    marker = world.tcp_position()
    eye = world.camera_pose[:3, 3]
    ray = (marker - eye) / np.linalg.norm(marker - eye)
    aside = np.cross(ray, [0.0, 0.0, 1.0])
    aside /= np.linalg.norm(aside)
    frame = None
    for offset in np.linspace(0.0, 0.06, 13):
        candidate = scene(world, POSTURE, marker + 0.15 * ray + offset * aside)
        if 0.2 < candidate['visible']['target'] < 0.6 and candidate['visible']['hand'] > 0.99:
            frame = candidate
            break
    assert frame is not None, 'no partly hidden ball found'
    ns = 4_000_000_000
    publish_frame(probe, tracker, world, frame, ns)
    assert wait_processed(probe, tracker, ns)
    probe.spin_for(0.3)
    assert not stamped(tracker['target'], ns)
    assert np.linalg.norm(np.array(xyz(stamped(tracker['hand'], ns)[0])) - frame['hand']) < 2e-3
    reports = [statuses(m) for m in tracker['diagnostics']
               if any(v.get('stamp_ns') == str(ns) for v in statuses(m).values())]
    assert reports[0]['tracker/target']['reason'] == 'occluded'
    assert float(reports[0]['tracker/target']['area_ratio']) < 0.8


def test_malformed_images_are_dropped_with_a_warning_and_the_node_goes_on(world, probe, tracker):
    frame = scene(world, POSTURE, BALL)
    ns = 5_000_000_000
    good = image_msg(probe, frame['rgb'], 'rgb8', ns)
    short = probe.message('sensor_msgs/msg/Image', height=good.height, width=good.width,
                          encoding='rgb8', is_bigendian=0, step=good.step,
                          data=bytes(good.data)[:1000])
    mono = probe.message('sensor_msgs/msg/Image', height=4, width=4, encoding='mono8',
                         is_bigendian=0, step=4, data=bytes(16))
    depth_as_colour = image_msg(probe, frame['depth'], '32FC1', ns)
    for msg in (short, mono):
        set_stamp(msg.header, ns)
        tracker['colour'].publish(msg)
    tracker['colour'].publish(depth_as_colour)
    tracker['depth'].publish(image_msg(probe, frame['rgb'], 'rgb8', ns + 1))
    # The colour and depth warnings come from two subscriptions, in either order: wait
    # for the one asked about, not for the first of them.
    assert tracker['node'].wait_log(r'dropped a (colour|depth) image', 10.0)
    assert tracker['node'].wait_log(r'image data has 1000 bytes', 10.0), tracker['node'].log()
    probe.spin_for(0.3)
    assert not stamped(tracker['hand'], ns)
    # A good frame afterwards is tracked as usual.
    publish_frame(probe, tracker, world, frame, ns + 2)
    assert probe.spin_until(lambda: stamped(tracker['hand'], ns + 2), 10.0)
    assert tracker['node'].alive()


def test_colour_and_depth_are_paired_by_their_stamps(world, probe, tracker):
    early = scene(world, POSTURE, BALL)
    late = scene(world, MID + np.array([0.6, 0.0, 0.3, 0.0]), BALL)
    ns = 6_000_000_000
    tracker['info'].publish(info_msg(probe, world, ns))
    # Colour of one instant with depth of another: no frame yet.
    tracker['colour'].publish(image_msg(probe, early['rgb'], 'rgb8', ns))
    tracker['depth'].publish(image_msg(probe, late['depth'], '32FC1', ns + 10_000_000))
    probe.spin_for(0.5)
    assert not stamped(tracker['hand'], ns) and not stamped(tracker['hand'], ns + 10_000_000)
    # The depth of the first instant completes it; then the second instant's colour.
    tracker['depth'].publish(image_msg(probe, early['depth'], '32FC1', ns))
    assert probe.spin_until(lambda: stamped(tracker['hand'], ns), 10.0)
    assert np.linalg.norm(np.array(xyz(stamped(tracker['hand'], ns)[0])) - early['hand']) < 2e-3
    tracker['colour'].publish(image_msg(probe, late['rgb'], 'rgb8', ns + 10_000_000))
    assert probe.spin_until(lambda: stamped(tracker['hand'], ns + 10_000_000), 10.0)
    assert np.linalg.norm(np.array(xyz(stamped(tracker['hand'], ns + 10_000_000)[0])) -
                          late['hand']) < 2e-3


def test_dsm_with_the_hand_seen_through_the_camera_gets_closer_to_a_still_target(
        tmp_path, probe):
    """
    The vision graph in lock-step: a pybullet arm films itself, the tracker publishes
    the hand, a DSM controller learns from babbling and then reaches. The probe
    conducts (phases, ticks, a still target) and measures with the joint states.
    """
    from katana_sm.core.katana import KatanaArm

    # This arm's camera on topics of its own (the frame tests' tracker listens to
    # /camera/...), and its ball out of sight: only the hand is tracked here.
    cameras = tuple((CAMERA + t, '/dsm' + CAMERA + t)
                    for t in ('image_raw', 'depth/image_raw', 'camera_info'))
    arm_params = {'backend': 'pybullet', 'mode': 'lockstep', 'publish_hand': False,
                  'camera_rate_hz': 100.0, 'lockstep_stall_s': 0.2,
                  'ball_topic': '/dsm/ball_position'}
    nodes = [
        NodeProcess('katana_sm.nodes.arm_sim', tmp_path / 'arm.log', namespace='/dsm',
                    parameters=arm_params, remaps=cameras),
        NodeProcess('katana_sm.nodes.tracker', tmp_path / 'tracker.log', namespace='/dsm',
                    parameters={'objects': ['hand'], 'image_qos': 'reliable'},
                    remaps=cameras),
        NodeProcess('katana_sm.nodes.controller:dsm_controller', tmp_path / 'dsm.log',
                    namespace='/dsm',
                    parameters={'mode': 'lockstep'},
                    remaps=(('babble_commands', '/babble_commands'),)),
        NodeProcess('katana_sm.nodes.babbling', tmp_path / 'babbling.log',
                    parameters={'mode': 'lockstep', 'arms': ['/dsm'], 'seed': 3}),
    ]
    try:
        states = probe.listen('sensor_msgs/msg/JointState', '/dsm/joint_states', depth=1000)
        seen = probe.listen('geometry_msgs/msg/PointStamped', '/dsm/hand_position', depth=1000)
        metrics = probe.listen('diagnostic_msgs/msg/DiagnosticArray', '/dsm/metrics')
        phase_pub = probe.publisher('std_msgs/msg/String', '/experiment/phase')
        target_pub = probe.publisher('geometry_msgs/msg/PointStamped', '/target_position')
        ball_pub = probe.publisher('geometry_msgs/msg/PointStamped', '/dsm/ball_position')
        # The controller and the babbling node and the arm all follow the phase.
        assert probe.wait_matched(phase_pub, count=3), [n.log() for n in nodes]
        assert probe.wait_matched(target_pub) and probe.wait_matched(ball_pub)
        ball_pub.publish(point(probe, (0.0, 0.0, -3.0), 0))
        assert probe.spin_until(lambda: states and metrics, 30.0), [n.log() for n in nodes]

        def phase(name):
            count = len(metrics)
            phase_pub.publish(probe.message('std_msgs/msg/String', data=name))
            assert probe.spin_until(lambda: any(
                statuses(m).get('DSM', {}).get('phase') == name for m in metrics[count:]),
                10.0), nodes[2].log()

        def tick(action):
            last = stamp_ns(states[-1].header)
            action(last)
            assert probe.spin_until(lambda: stamp_ns(states[-1].header) > last, 10.0), \
                [n.log()[-2000:] for n in nodes]

        phase('babble')
        for _ in range(500):
            tick(lambda last: phase_pub.publish(probe.message('std_msgs/msg/String',
                                                              data='babble')))
        phase('reach')
        body = KatanaArm()
        # Entering reach puts the arm at the evaluation start posture (mid-range).
        start_posture = body.mid_posture()
        assert probe.spin_until(lambda: np.allclose(states[-1].position, start_posture,
                                                    atol=1e-3), 10.0)
        target = body.forward(start_posture + np.array([0.25, 0.2, -0.25, 0.2]))
        errors = [np.linalg.norm(body.forward(start_posture) - target)]
        for _ in range(150):
            tick(lambda last: target_pub.publish(point(probe, target, last)))
            errors.append(np.linalg.norm(body.forward(np.array(states[-1].position)) - target))
        neurons = [int(statuses(m)['DSM']['neurons']) for m in metrics if 'DSM' in statuses(m)]
        assert max(neurons) > 0
        assert len(seen) > 450  # the hand was seen through the camera nearly all the time
        # 115 mm away at the start. The physical arm follows a command a few periods
        # late, so a greedy one-step choice circles the target (the oracle too, by
        # about 27 mm on average): judge the last 50 steps, not the last one.
        settled = np.mean(errors[-50:])
        assert settled < 0.5 * errors[0], (errors[0], settled)
        assert min(errors[-50:]) < 0.25 * errors[0], (errors[0], min(errors[-50:]))
        assert all(n.alive() for n in nodes)
    finally:
        for node in nodes:
            node.stop()
