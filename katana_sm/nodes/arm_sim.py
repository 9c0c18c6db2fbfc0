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
``arm_sim``: a simulated Katana that speaks like a ros2_control stack.

It publishes ``joint_states`` like ``joint_state_broadcaster`` and takes
velocities on ``forward_velocity_controller/commands``
(``std_msgs/Float64MultiArray``, rad/s) like a JointGroupVelocityController,
positions on ``forward_position_controller/commands`` like a
JointGroupPositionController, and ``trajectory_msgs/JointTrajectory`` on
``joint_trajectory_controller/joint_trajectory``. Joint and speed limits are
clamped whatever it is sent, and with no command for ``watchdog_s`` the arm
stops (:class:`katana_sm.core.driver.ArmDriver`). As the simulator knows the
hand, it also publishes ``hand_position`` (``geometry_msgs/PointStamped`` in
``base_link``), which a tracker publishes on a real set-up.
``arm.variant`` (``300``, the default, or ``400``) is the Katana it simulates:
its links and its joint and speed limits, in the joint convention of the published
descriptions (:mod:`katana_sm.core.katana`).

``backend: kinematic`` integrates the driver itself (positions move by exactly
the clamped command). ``backend: pybullet`` drives a physics world
(:class:`katana_sm.sim.arms.PybulletArm`: gravity, motor torques, our own speed
clamp) with the same driver, and films it: ``/camera/image_raw`` (``rgb8``),
``/camera/depth/image_raw`` (``32FC1``, metres along the optical axis) and
``/camera/camera_info`` at ``camera_rate_hz``, stamped like the joint state of
the same instant; the target ball sits at the last point received on
``ball_topic`` (``/target_position``). A tracker then publishes the hand, and
``publish_hand`` (the simulator's ground truth) is usually off. The physical arm
follows a command within its ``max_acceleration`` (rad/s^2; the world's 40 by
default, about 2.5 periods to reach 1 rad/s), with ``physics_substeps`` steps
per period.

``mode: lockstep`` advances one control period per command received and
stamps messages with simulated time, so an experiment runs as fast as messages
go round; ``mode: realtime`` integrates on a timer at ``rate_hz``. With a
camera in a lock-step loop a controller waits for a hand the tracker may not
see (the hand hides its marker): ``lockstep_stall_s`` > 0 then lets the arm go
on for one period, under its last command, when nothing came that long after
a new state; 0 (the default) waits for ever.

``emulate: forward_controller`` makes it behave as a real arm behind ros2_control's
forward command controllers instead: it holds the last command, clamps nothing (a
joint goes past its limit, or faster than its speed limit, if told to) and has no
watchdog. It shows what a controller guarantees by itself; its diagnostics report
how far a joint was ever taken past a limit (``beyond_limits_rad``) and the largest
speed over the limit it was made to move at (``speed_ratio``).

``emulate: katana_stack`` makes it the Katana 400 6M180's ROS 2 stack
(:mod:`katana_sm.core.katana_stack`; its parameters are ``stack.*``, and
``config/katana_stack.yaml`` sets them with ``rate_hz: 7.0``): ``joint_states``
lists the seven joints of its joint_state_broadcaster (the wrist roll and the
fingers too, efforts NaN); the only command it takes is a trajectory on
``<stack.arm_controller>/joint_trajectory`` (``arm_controller/joint_trajectory``),
checked by the rules of its JointTrajectoryController and in its words
(:mod:`katana_sm.core.jtc`; a refused one is logged as an error and counted in
the diagnostics, ``trajectories_refused``) and followed as it follows one; it
clamps nothing and has no watchdog, and the diagnostics keep how far a joint was
taken past a limit. The arm is ``arm.variant``'s (``config/katana_stack.yaml``
sets the 400 6M180, the stack's). The arm answers a
trajectory one update after it was computed, as hardware does (in lock-step,
within the update).

``robot_description`` (``std_msgs/String``, reliable and transient local, depth 1, as
robot_state_publisher publishes it, so a viewer that joins late still gets it) is the
URDF of the arm it simulates (:func:`katana_sm.sim.description.robot_description`: its
variant, its tool, the joints of its ``joint_states``, the stack's seven when it
emulates the stack), published again when the tool is attached.
``publish_description: false`` publishes none, for a set-up where something else
describes the arm.

It follows ``/experiment/phase``: entering ``reach`` puts the arm at the
evaluation start posture (and leaving it puts the arm back where babbling left
it, as the harness does; ``phase_postures: false`` leaves the arm where it is,
as a real arm stays); the first ``tool`` attaches the tool. Every phase change
is answered with a new ``joint_states``.
"""

from katana_sm.core.config import check_choice, check_range, ConfigError
from katana_sm.core.driver import ArmDriver, CommandError
from katana_sm.core.jtc import TrajectoryRefused
from katana_sm.core.katana import DEFAULT_VARIANT, JOINT_NAMES, katana_variant, KatanaArm
from katana_sm.core.katana_stack import KatanaStackArm, KatanaStackConfig
from katana_sm.core.poses import pose_from_position_quaternion
from katana_sm.ros.interface import Node, run
from katana_sm.ros.messages import (BadMessage, make_diagnostics, make_point, read_array,
                                    read_point, set_stamp)
from katana_sm.sim.arms import DEFAULT_CAMERA_ORIENTATION, DEFAULT_CAMERA_POSITION
from katana_sm.sim.arms import DEFAULT_MAX_ACCELERATION, KinematicArm
from katana_sm.sim.description import robot_description
from katana_sm.vision.image import image_payload
import numpy as np


class ArmSim(Node):
    """The simulated arm node."""

    def __init__(self):
        super().__init__('arm_sim')
        # The variant first: its limits give the default postures (mid-range on every joint).
        variant = katana_variant(self.declare_parameter('arm.variant', DEFAULT_VARIANT))
        mid_posture = KatanaArm(variant=variant).mid_posture().tolist()
        p = self.declare_parameters({
            'backend': 'kinematic',
            'emulate': 'none',
            'mode': 'realtime',
            'rate_hz': 100.0,
            'watchdog_s': 0.5,
            'initial_positions': mid_posture,
            'eval_start_positions': mid_posture,
            'tool_length': 0.15,
            'frame_id': 'base_link',
            'publish_hand': True,
            'idle_republish_s': 0.2,
            'velocity_controller': 'forward_velocity_controller',
            'position_controller': 'forward_position_controller',
            'trajectory_controller': 'joint_trajectory_controller',
            'lockstep_stall_s': 0.0,
            'physics_substeps': 2,
            'max_acceleration': DEFAULT_MAX_ACCELERATION,
            'camera_rate_hz': 30.0,
            'camera_width': 320,
            'camera_height': 240,
            'camera_fov_deg': 60.0,
            'camera_position': list(DEFAULT_CAMERA_POSITION),
            'camera_orientation': list(DEFAULT_CAMERA_ORIENTATION),
            'camera_frame_id': 'camera_color_optical_frame',
            'ball_topic': '/target_position',
            'phase_postures': True,
            'publish_description': True,
        })
        self.stack = self.declare_config(KatanaStackConfig(), 'stack.')
        p['arm.variant'] = variant.name
        self.params = p
        self._validate(p)
        self.body = KatanaArm(variant=variant)
        self.joint_names = list(JOINT_NAMES)
        initial = self._posture(p['initial_positions'], 'initial_positions')
        self.eval_start = self._posture(p['eval_start_positions'], 'eval_start_positions')
        self.driver = ArmDriver(self.body.space.joint_low, self.body.space.joint_high,
                                variant.speed_limits, p['watchdog_s'], initial,
                                forward_controller=p['emulate'] == 'forward_controller')
        self.dt = 1.0 / p['rate_hz']
        self.lockstep = p['mode'] == 'lockstep'
        self.emulates_stack = p['emulate'] == 'katana_stack'
        if self.emulates_stack:
            self.arm = KatanaStackArm(self.stack, initial, one_period_late=not self.lockstep,
                                      variant=variant)
        else:
            self.arm = self._make_arm(p)
        self.sim_ns = 0
        self.phase = None
        self._babble_posture = None
        self._tool_on = False
        self._last_activity = self.now_s()
        self._last_state_s = self.now_s()
        self._last_state_ns = None
        self._last_frame_ns = None
        self.frames = 0

        self.joint_pub = self.create_publisher('sensor_msgs/msg/JointState', 'joint_states')
        # A deep history: the recorder measures every stop with these samples, and a
        # reliable writer drops the ones a lagging reader has not taken once it is full.
        # Transient local: a durable reader that this arm discovers late (pairwise discovery
        # may wait for the next announcement, seconds) still gets what it missed.
        self.hand_pub = (self.create_publisher('geometry_msgs/msg/PointStamped', 'hand_position',
                                               depth=1000, latched=True)
                         if p['publish_hand'] else None)
        self.diag_pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                              'diagnostics')
        self.description_pub = (self.create_publisher('std_msgs/msg/String',
                                                      'robot_description', depth=1,
                                                      latched=True)
                                if p['publish_description'] else None)
        if self.emulates_stack:
            # The stack's only command interface for the arm is its trajectory controller.
            self.create_subscription('trajectory_msgs/msg/JointTrajectory', self.stack.topic,
                                     self.on_stack_trajectory)
        else:
            self.create_subscription('std_msgs/msg/Float64MultiArray',
                                     p['velocity_controller'] + '/commands', self.on_velocity)
            self.create_subscription('std_msgs/msg/Float64MultiArray',
                                     p['position_controller'] + '/commands', self.on_position)
            self.create_subscription('trajectory_msgs/msg/JointTrajectory',
                                     p['trajectory_controller'] + '/joint_trajectory',
                                     self.on_trajectory)
        self.create_subscription('std_msgs/msg/String', '/experiment/phase', self.on_phase)
        if self.arm.has_camera:
            self.image_pub = self.create_publisher('sensor_msgs/msg/Image', '/camera/image_raw',
                                                   depth=2)
            self.depth_pub = self.create_publisher('sensor_msgs/msg/Image',
                                                   '/camera/depth/image_raw', depth=2)
            self.info_pub = self.create_publisher('sensor_msgs/msg/CameraInfo',
                                                  '/camera/camera_info', depth=2)
            self.create_subscription('geometry_msgs/msg/PointStamped', p['ball_topic'],
                                     self.on_ball)
            self._camera_period_ns = int(round(1e9 / p['camera_rate_hz']))
        if self.lockstep:
            self.create_timer(p['idle_republish_s'], self.on_idle)
            if p['lockstep_stall_s'] > 0:
                self.create_timer(0.5 * p['lockstep_stall_s'], self.on_stall)
        else:
            self.create_timer(self.dt, self.on_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        self.publish_description()
        self.publish_state()

    # -- parameters ----------------------------------------------------------------------

    def _validate(self, p):
        check_choice('backend', p['backend'], ('kinematic', 'pybullet'))
        check_choice('emulate', p['emulate'], ('none', 'forward_controller', 'katana_stack'))
        if p['emulate'] != 'none' and p['backend'] != 'kinematic':
            raise ConfigError('emulate', f"the {p['emulate']} emulation runs on the "
                              'kinematic backend (the physics world has joint limits)')
        check_choice('mode', p['mode'], ('lockstep', 'realtime'))
        check_range('rate_hz', p['rate_hz'], 0.0, 10_000.0, low_open=True)
        check_range('watchdog_s', p['watchdog_s'], 0.0, 3600.0, low_open=True)
        check_range('tool_length', p['tool_length'], 0.0, 1.0)
        check_range('idle_republish_s', p['idle_republish_s'], 0.0, 60.0, low_open=True)
        check_range('lockstep_stall_s', p['lockstep_stall_s'], 0.0, 3600.0)
        check_range('physics_substeps', p['physics_substeps'], 1, 1000)
        check_range('max_acceleration', p['max_acceleration'], 0.0, 1e6, low_open=True)
        # Frames are rendered on the arm's own ticks: never faster than they come.
        check_range('camera_rate_hz', p['camera_rate_hz'], 0.0,
                    p['rate_hz'] if p['backend'] == 'pybullet' else 1e6, low_open=True)
        check_range('camera_width', p['camera_width'], 8, 8192)
        check_range('camera_height', p['camera_height'], 8, 8192)
        check_range('camera_fov_deg', p['camera_fov_deg'], 1.0, 170.0)
        for key, size in (('camera_position', 3), ('camera_orientation', 4)):
            values = np.asarray(p[key], dtype=float)
            if values.shape != (size,) or not np.all(np.isfinite(values)):
                raise ConfigError(key, f'needs {size} finite numbers, got {p[key]!r}')

    def _make_arm(self, p):
        if p['backend'] == 'kinematic':
            return KinematicArm(self.driver, variant=p['arm.variant'])
        from katana_sm.sim.arms import PybulletArm
        try:
            pose = pose_from_position_quaternion(p['camera_position'], p['camera_orientation'])
        except ValueError as err:
            raise ConfigError('camera_orientation', str(err)) from None
        return PybulletArm(self.driver, self.dt, substeps=p['physics_substeps'],
                           camera_pose=pose, width=p['camera_width'],
                           height=p['camera_height'], vertical_fov_deg=p['camera_fov_deg'],
                           max_acceleration=p['max_acceleration'], variant=p['arm.variant'])

    def _posture(self, values, key):
        values = np.asarray(values, dtype=float)
        if values.shape != (len(JOINT_NAMES),):
            raise ConfigError(key, f'needs {len(JOINT_NAMES)} joint positions, '
                              f'got {values.size}')
        return self.body.clamp(values)

    # -- time ------------------------------------------------------------------------------

    def _now_ns(self):
        return self.sim_ns if self.lockstep else int(self.now_s() * 1e9)

    def _advance(self):
        """Advance the arm by one control period."""
        now_s = self._now_ns() * 1e-9
        self.arm.update(now_s, self.dt)
        if self.lockstep:
            self.sim_ns += int(round(self.dt * 1e9))

    # -- commands --------------------------------------------------------------------------

    def _command(self, what, apply):
        try:
            apply()
        except (BadMessage, CommandError) as err:
            self.logger.warning(f'dropped a {what} command: {err}', throttle_duration_sec=2.0,
                                throttle_key=what)
            return
        self._last_activity = self.now_s()
        if self.lockstep:
            self._advance()
            self.publish_state()

    def on_velocity(self, msg):
        now = self._now_ns() * 1e-9
        self._command('velocity', lambda: self.driver.command_velocity(
            read_array(msg, len(self.joint_names), 'velocity command'), now))

    def on_position(self, msg):
        now = self._now_ns() * 1e-9
        self._command('position', lambda: self.driver.command_position(
            read_array(msg, len(self.joint_names), 'position command'), now))

    def on_trajectory(self, msg):
        now = self._now_ns() * 1e-9

        def apply():
            names = list(msg.joint_names)
            if sorted(names) != sorted(self.joint_names):
                raise BadMessage(f'trajectory joints {names} are not {self.joint_names}')
            order = [names.index(j) for j in self.joint_names]
            if not msg.points:
                raise BadMessage('trajectory has no points')
            times, positions = [], []
            for point in msg.points:
                pos = list(point.positions)
                if len(pos) != len(names):
                    raise BadMessage(f'trajectory point has {len(pos)} positions for '
                                     f'{len(names)} joints')
                times.append(point.time_from_start.sec + point.time_from_start.nanosec * 1e-9)
                positions.append([pos[i] for i in order])
            self.driver.command_trajectory(times, positions, now)

        self._command('trajectory', apply)

    def on_stack_trajectory(self, msg):
        try:
            self.arm.receive(msg, self._now_ns() * 1e-9)
        except TrajectoryRefused as err:
            self.logger.error(f'[{self.stack.arm_controller}] {err}',
                              throttle_duration_sec=1.0)
        self._last_activity = self.now_s()
        if self.lockstep:
            # The stack's clock runs whether or not it took the trajectory.
            self._advance()
            self.publish_state()

    def on_phase(self, msg):
        phase = str(msg.data)
        if phase == self.phase:
            return
        previous, self.phase = self.phase, phase
        if phase == 'tool' and not self._tool_on:
            self._tool_on = True
            self.body = self.body.with_tool(self.params['tool_length'])
            self.arm.attach_tool(self.params['tool_length'])
            self.logger.info(f'tool attached: last segment +{self.params["tool_length"]} m')
            self.publish_description()
        if phase == 'reach' and self.params['phase_postures']:
            self._babble_posture = np.array(self.arm.positions(), dtype=float)
            self.arm.move_to(self.eval_start.copy())
        elif previous == 'reach' and self._babble_posture is not None:
            self.arm.move_to(self._babble_posture)
            self._babble_posture = None
        self.arm.hold(self._now_ns() * 1e-9)
        # Every phase change is answered with a new state (one period later in
        # lock-step), which tells the experiment that this arm has followed it.
        if self.lockstep:
            self.sim_ns += int(round(self.dt * 1e9))
        self.publish_state()

    # -- timers ----------------------------------------------------------------------------

    def on_tick(self):
        self._advance()
        self.publish_state()

    def on_idle(self):
        # In lock-step nothing moves without a command: repeat the state so that a
        # controller that (re)joins late gets it.
        if self.now_s() - self._last_activity >= self.params['idle_republish_s']:
            self.publish_state()

    def on_stall(self):
        # A controller waiting for a hand the camera did not see would wait for ever:
        # time goes on, the arm under its last command, and a new frame comes.
        if self.phase is not None and \
                self.now_s() - self._last_state_s >= self.params['lockstep_stall_s']:
            self._advance()
            self.publish_state()

    def on_ball(self, msg):
        try:
            self.arm.place_ball(read_point(msg, 'ball position'))
        except BadMessage as err:
            self.logger.warning(f'dropped a ball position: {err}', throttle_duration_sec=2.0)

    def publish_description(self):
        """Publish the URDF of the arm as it is now (latched: the last one is what joins)."""
        if self.description_pub is None:
            return
        text = robot_description(self.params['tool_length'] if self._tool_on else 0.0,
                                 variant=self.params['arm.variant'],
                                 stack_joints=self.emulates_stack)
        self.description_pub.publish(self.message_type('std_msgs/msg/String')(data=text))

    def publish_state(self):
        ns = self._now_ns()
        if self.emulates_stack:
            names, positions, velocities, efforts = self.arm.joint_state()
        else:
            names, positions, efforts = list(self.joint_names), self.arm.positions(), []
            positions, velocities = np.asarray(positions).tolist(), self.arm.velocities()
            velocities = np.asarray(velocities).tolist()
        msg = self.message_type('sensor_msgs/msg/JointState')(
            name=names, position=positions, velocity=velocities, effort=efforts)
        set_stamp(msg.header, ns)
        self.joint_pub.publish(msg)
        if self.hand_pub is not None:
            self.hand_pub.publish(make_point(self, self.arm.hand(), ns,
                                             self.params['frame_id']))
        if self.arm.has_camera and (self._last_frame_ns is None or ns - self._last_frame_ns
                                    >= self._camera_period_ns - self.dt * 5e8):
            self.publish_frame(ns)
        if ns != self._last_state_ns:
            self._last_state_ns = ns
            self._last_state_s = self.now_s()

    def publish_frame(self, ns):
        """Render the camera and publish colour, depth and camera info stamped ``ns``."""
        rgb, depth = self.arm.render()
        frame_id = self.params['camera_frame_id']
        # The intrinsics first, so a tracker has them when the first images arrive.
        info = self.arm.camera_info()
        msg = self.message_type('sensor_msgs/msg/CameraInfo')(
            height=info['height'], width=info['width'],
            distortion_model=info['distortion_model'], d=info['d'], k=info['k'],
            r=info['r'], p=info['p'])
        set_stamp(msg.header, ns)
        msg.header.frame_id = frame_id
        self.info_pub.publish(msg)
        image_cls = self.message_type('sensor_msgs/msg/Image')
        for pub, array, encoding in ((self.image_pub, rgb, 'rgb8'),
                                     (self.depth_pub, depth, '32FC1')):
            height, width, step, data = image_payload(array, encoding)
            msg = image_cls(height=height, width=width, encoding=encoding, is_bigendian=0,
                            step=step, data=data)
            set_stamp(msg.header, ns)
            msg.header.frame_id = frame_id
            pub.publish(msg)
        self._last_frame_ns = ns
        self.frames += 1

    def publish_diagnostics(self):
        values = {'stopped_by_watchdog': self.driver.stopped_by_watchdog, 'tool': self._tool_on,
                  'mode': self.params['mode'], 'phase': self.phase,
                  'backend': self.params['backend'], 'frames': self.frames,
                  'emulate': self.params['emulate'],
                  'beyond_limits_rad': self.driver.beyond_limits,
                  'speed_ratio': self.driver.speed_ratio}
        level = 1 if self.driver.stopped_by_watchdog else 0
        message = 'stopped: no command within the watchdog time' if level else 'ok'
        if self.emulates_stack:
            arm = self.arm
            values.update(stopped_by_watchdog=False, beyond_limits_rad=arm.beyond_limits,
                          beyond_limits_joint=arm.beyond_limits_joint,
                          speed_ratio=arm.speed_ratio, trajectories_accepted=arm.accepted,
                          trajectories_refused=arm.refused, last_refusal=arm.last_refusal)
            level = 1 if arm.refused else 0
            message = (f'{arm.refused} trajectories refused: {arm.last_refusal}'
                       if arm.refused else 'ok')
        self.diag_pub.publish(make_diagnostics(self, self._now_ns(), 'arm_sim', values,
                                               level=level, message=message))

    def destroy_node(self):
        try:
            self.arm.close()
        finally:
            super().destroy_node()


def main(args=None):
    run(ArmSim, args)


if __name__ == '__main__':
    main()
