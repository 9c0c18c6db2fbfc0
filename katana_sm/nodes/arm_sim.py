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

``mode: lockstep`` advances one control period per command received and
stamps messages with simulated time, so an experiment runs as fast as messages
go round; ``mode: realtime`` integrates on a timer at ``rate_hz``.

It follows ``/experiment/phase``: entering ``reach`` puts the arm at the
evaluation start posture (and leaving it puts the arm back where babbling left
it, as the harness does); the first ``tool`` attaches the tool. Every phase
change is answered with a new ``joint_states``.
"""

from katana_sm.core.config import check_choice, check_range, ConfigError
from katana_sm.core.driver import ArmDriver, CommandError
from katana_sm.core.katana import JOINT_NAMES, KatanaArm, SPEED_LIMITS_RAD_S
from katana_sm.nodes._edge import (BadMessage, make_diagnostics, make_point, read_array,
                                   set_stamp)
from katana_sm.ros.interface import Node, run
import numpy as np

#: The default start posture: mid-range on every joint.
MID_POSTURE = KatanaArm().mid_posture().tolist()


class ArmSim(Node):
    """The simulated arm node."""

    def __init__(self):
        super().__init__('arm_sim')
        p = self.declare_parameters({
            'backend': 'kinematic',
            'mode': 'realtime',
            'rate_hz': 100.0,
            'watchdog_s': 0.5,
            'initial_positions': MID_POSTURE,
            'eval_start_positions': MID_POSTURE,
            'tool_length': 0.15,
            'frame_id': 'base_link',
            'publish_hand': True,
            'idle_republish_s': 0.2,
            'velocity_controller': 'forward_velocity_controller',
            'position_controller': 'forward_position_controller',
            'trajectory_controller': 'joint_trajectory_controller',
        })
        self.params = p
        self._validate(p)
        self.body = KatanaArm()
        self.joint_names = list(JOINT_NAMES)
        initial = self._posture(p['initial_positions'], 'initial_positions')
        self.eval_start = self._posture(p['eval_start_positions'], 'eval_start_positions')
        self.driver = ArmDriver(self.body.space.joint_low, self.body.space.joint_high,
                                SPEED_LIMITS_RAD_S, p['watchdog_s'], initial)
        self.dt = 1.0 / p['rate_hz']
        self.lockstep = p['mode'] == 'lockstep'
        self.sim_ns = 0
        self.phase = None
        self._babble_posture = None
        self._tool_on = False
        self._last_activity = self.now_s()

        self.joint_pub = self.create_publisher('sensor_msgs/msg/JointState', 'joint_states')
        self.hand_pub = (self.create_publisher('geometry_msgs/msg/PointStamped', 'hand_position')
                         if p['publish_hand'] else None)
        self.diag_pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                              'diagnostics')
        self.create_subscription('std_msgs/msg/Float64MultiArray',
                                 p['velocity_controller'] + '/commands', self.on_velocity)
        self.create_subscription('std_msgs/msg/Float64MultiArray',
                                 p['position_controller'] + '/commands', self.on_position)
        self.create_subscription('trajectory_msgs/msg/JointTrajectory',
                                 p['trajectory_controller'] + '/joint_trajectory',
                                 self.on_trajectory)
        self.create_subscription('std_msgs/msg/String', '/experiment/phase', self.on_phase)
        if self.lockstep:
            self.create_timer(p['idle_republish_s'], self.on_idle)
        else:
            self.create_timer(self.dt, self.on_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        self.publish_state()

    # -- parameters ----------------------------------------------------------------------

    def _validate(self, p):
        check_choice('backend', p['backend'], ('kinematic',))
        check_choice('mode', p['mode'], ('lockstep', 'realtime'))
        check_range('rate_hz', p['rate_hz'], 0.0, 10_000.0, low_open=True)
        check_range('watchdog_s', p['watchdog_s'], 0.0, 3600.0, low_open=True)
        check_range('tool_length', p['tool_length'], 0.0, 1.0)
        check_range('idle_republish_s', p['idle_republish_s'], 0.0, 60.0, low_open=True)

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
        self.driver.update(now_s, self.dt)
        if self.lockstep:
            self.sim_ns += int(round(self.dt * 1e9))

    # -- commands --------------------------------------------------------------------------

    def _command(self, what, apply):
        try:
            apply()
        except (BadMessage, CommandError) as err:
            self.logger.warning(f'dropped a {what} command: {err}', throttle_duration_sec=2.0)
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

    def on_phase(self, msg):
        phase = str(msg.data)
        if phase == self.phase:
            return
        previous, self.phase = self.phase, phase
        if phase == 'tool' and not self._tool_on:
            self._tool_on = True
            self.body = self.body.with_tool(self.params['tool_length'])
            self.logger.info(f'tool attached: last segment +{self.params["tool_length"]} m')
        if phase == 'reach':
            self._babble_posture = self.driver.positions.copy()
            self.driver.positions = self.eval_start.copy()
        elif previous == 'reach' and self._babble_posture is not None:
            self.driver.positions = self._babble_posture
            self._babble_posture = None
        self.driver.velocities[:] = 0.0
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

    def publish_state(self):
        ns = self._now_ns()
        msg = self.message_type('sensor_msgs/msg/JointState')(
            name=list(self.joint_names), position=self.driver.positions.tolist(),
            velocity=self.driver.velocities.tolist(), effort=[])
        set_stamp(msg.header, ns)
        self.joint_pub.publish(msg)
        if self.hand_pub is not None:
            hand = self.body.forward(self.driver.positions)
            self.hand_pub.publish(make_point(self, hand, ns, self.params['frame_id']))

    def publish_diagnostics(self):
        self.diag_pub.publish(make_diagnostics(
            self, self._now_ns(), 'arm_sim',
            {'stopped_by_watchdog': self.driver.stopped_by_watchdog, 'tool': self._tool_on,
             'mode': self.params['mode'], 'phase': self.phase},
            level=1 if self.driver.stopped_by_watchdog else 0,
            message='stopped: no command within the watchdog time'
            if self.driver.stopped_by_watchdog else 'ok'))


def main(args=None):
    run(ArmSim, args)


if __name__ == '__main__':
    main()
