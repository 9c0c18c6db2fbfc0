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
The controller node: one strategy driving one arm, for every strategy.

``ros2 run katana_sm as_controller`` (``dsm_controller``, ``rl_controller``: each
strategy's :attr:`~katana_sm.core.strategies.strategy.Strategy.executable`) runs
this module with that strategy (:data:`katana_sm.core.strategies.STRATEGIES`); the
node is named after the executable and declares the strategy's parameters
(``as.*``, ``dsm.*``, ``rl.*``) with its defaults on the Katana. The launcher runs
it as ``katana_sm.nodes.controller:<executable>``.

A controller is the single writer of its arm's command topic. It listens to
``joint_states`` and ``hand_position`` (its arm), ``babble_commands`` (the
babbling node's command in joint steps), ``/target_position`` and
``/experiment/phase``; each cycle it runs :class:`katana_sm.core.controller.ControllerCore`
and writes velocities to ``<velocity_controller>/commands`` (default), positions
to ``<position_controller>/commands``, or a one-point trajectory to
``<trajectory_controller>/joint_trajectory``.

A cycle runs when a go signal (a babbling command, or a target when reaching)
has arrived and the arm's state is newer than at the last cycle; in
``mode: lockstep`` the hand and the target must carry the joint state's stamp,
in ``realtime`` the hand must be newer than at the last cycle too, and within
``sync_tolerance_s`` of the joint state (so that a posture is never paired with
the previous period's hand). With no fresh
joint state the controller sends nothing and waits (a warning says so), and it
resumes when the arm comes back; in real time, cycles further apart than
``stream_gap_s`` (default three control periods) break the model's sample
stream, so no law is learned across a gap in the inputs.

The controller is safe by itself, not only behind a safe arm (a real arm's
ros2_control forward controllers hold the last command, clamp nothing and have
no watchdog); see :mod:`katana_sm.core.controller`. It never commands a joint
faster than ``controller.speed_limits`` (the Katana's 2.21/1.19/1.19/2.21 rad/s by
default) nor past or further into a joint limit, and a ``step`` that
``controller.rate_hz`` would send faster than a limit is refused at start, naming
both. In real time, when no command could be sent for ``controller.input_timeout_s``
(ten periods by default: 0.1 s at 100 Hz) because an input went stale, it sends
the stop (zero velocity; on a position or trajectory interface, the current
posture held), at most one period later, and names the stale input. It sends the
stop too when it shuts down (SIGINT, SIGTERM, the end of a launch) and when its
step raises, before the exception ends the node. A SIGKILLed controller can send
nothing: that case is the arm's own watchdog's.

Each reaching trial draws from its strategy's trial generator, if it has one (RL's
exploration noise): of ``seed``, the babbling cycles the controller ran before it and
whether the tool is on. In lock-step those cycles are the harness's babbling steps, so
the graph draws what the harness draws for the same evaluation.

The model's checkpoint (``checkpoint`` parameter) is loaded at start if the file
exists, and saved every ``checkpoint_period_s`` and at shutdown, atomically. A
checkpoint whose model configuration (its strategy's group of values, ``dsm.*`` for
DSM, and the ``step`` of its sensorimotor space) differs from the declared one is
refused at start, naming every differing key, unless ``checkpoint_overrides: true`` keeps the
checkpoint's configuration (with a warning naming them). A checkpoint records the
arm its model learned on (``arm.variant``, ``300`` or ``400``, and the joint
convention); one of another arm, or from before the arm was recorded, is refused
whatever ``checkpoint_overrides`` says. What was loaded and from where is logged.
A controller that did not start (a bad parameter, a refused
checkpoint) writes nothing, and one whose step raised does not save its model
(the periodic save before the failure stays).
For viewers (``view.*``, :class:`katana_sm.core.view.ViewConfig`; ``docs/viewing.md``)
it publishes ``markers`` (``visualization_msgs/MarkerArray`` in ``view.frame_id``,
``world``, each marker's pose at ``view.offset``): the arm as a line strip through its
joint frames, from its own kinematics at the posture it read, the hand and the target it
was given, at most ``view.rate_hz`` times a second; at each stop the reaching task
announces on ``/experiment/events``, the arm then and every finished stop's error as a
line from hand to target; at each evaluation's end the target path and the hand's.
What the model learned (its strategy's ``learned_points``: AS's categories, DSM's
prototypes at the hand of each one's posture, a cloud per layer) goes to
``learned_markers`` (transient local, depth 1) every ``view.learned_period_s`` when it
changed and at each evaluation's start. None of it is computed in the control cycle,
which only hands the scene its state.
``thread_priority`` (1-99; 0, the default, leaves scheduling alone) runs the
process under ``SCHED_FIFO``, as ros2_control's controller manager does, which
keeps the latency's tail short on a loaded machine; without the privilege it
warns and carries on.
"""

import os

from katana_sm.core.babbling import BabblingConfig, GoalBabbling
from katana_sm.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from katana_sm.core.config import as_dict, check_choice, check_range, config_differences
from katana_sm.core.controller import (check_speed, ControllerConfig, ControllerCore,
                                       PostureError)
from katana_sm.core.defaults import ArmConfig
from katana_sm.core.joints import JointSetMismatch, JointStateError
from katana_sm.core.katana import (arm_record, DEFAULT_TOOL_LENGTH_M, DEFAULT_VARIANT,
                                   JOINT_NAMES, katana_space, katana_variant, KatanaArm)
from katana_sm.core.strategies import by_executable, STRATEGIES, UnknownStrategy
from katana_sm.core.view import ArmScene, learned_shapes, ViewConfig
from katana_sm.ros.interface import Node, run
from katana_sm.ros.markers import marker_array
from katana_sm.ros.messages import (BadMessage, make_diagnostics, make_float_array,
                                    read_array, read_diagnostics, read_point, stamp_ns)
from katana_sm.ros.realtime import set_thread_priority
import numpy as np


class ControllerNode(Node):
    """
    A controller node around one strategy's model.

    :param strategy: a :class:`~katana_sm.core.strategies.strategy.Strategy`; the node's
        default name is its executable.
    """

    def __init__(self, strategy):
        super().__init__(strategy.executable)
        self.strategy = strategy
        model_config = self.declare_config(strategy.defaults(), strategy.prefix)
        self.control = self.declare_config(ControllerConfig(), 'controller.')
        explore = self.declare_config(BabblingConfig(), 'babble.')
        self.view_config = self.declare_config(ViewConfig(), 'view.')
        p = self.declare_parameters({
            'seed': 0,
            'tool_length': DEFAULT_TOOL_LENGTH_M,
            'step': ArmConfig().step,
            'arm.variant': DEFAULT_VARIANT,
            'mode': 'realtime',
            'sync_tolerance_s': 0.1,
            'stream_gap_s': 0.0,
            'checkpoint': '',
            'checkpoint_period_s': 60.0,
            'checkpoint_overrides': False,
            'metrics_period_s': 0.5,
            'thread_priority': 0,
            'velocity_controller': 'forward_velocity_controller',
            'position_controller': 'forward_position_controller',
            'trajectory_controller': 'joint_trajectory_controller',
        })
        check_choice('mode', p['mode'], ('lockstep', 'realtime'))
        check_range('step', p['step'], 0.0, 0.5, low_open=True)
        check_range('sync_tolerance_s', p['sync_tolerance_s'], 0.0, 3600.0)
        check_range('stream_gap_s', p['stream_gap_s'], 0.0, 3600.0)
        check_range('checkpoint_period_s', p['checkpoint_period_s'], 0.0, 1e6, low_open=True)
        check_range('metrics_period_s', p['metrics_period_s'], 0.0, 3600.0, low_open=True)
        check_range('thread_priority', p['thread_priority'], 0, 99)
        variant = katana_variant(p['arm.variant'])
        self.params = p
        self.lockstep = p['mode'] == 'lockstep'
        # Samples further apart than this do not make one stream: a law learned
        # across such a gap (the arm restarted, the hand was hidden) would be wrong.
        self._gap_ns = int(1e9 * (p['stream_gap_s'] or 3.0 / self.control.rate_hz))
        self._sync_ns = int(1e9 * p['sync_tolerance_s'])
        self.joint_names = list(JOINT_NAMES)
        # Before anything is read or sent: a step the rate would send too fast is refused.
        check_speed(p['step'], self.control, self.joint_names)
        space = katana_space(p['step'], variant=variant)
        # A checkpoint says which arm its model learned on; another arm's is refused.
        self.arm_record = arm_record(variant)
        self.checkpoint = os.path.abspath(p['checkpoint']) if p['checkpoint'] else ''
        self._step_failed = False
        # Outside its trials (each has its own generator) a model draws from the seed's.
        rng = np.random.default_rng(p['seed'])
        model = self._load_or_build(model_config, space, rng)
        explorer = tool_body = None
        if explore.mode == 'goal' and strategy.name in explore.goal_models:
            # The model seeks its own goals (an extension): the babbling commands only
            # pace the cycles. Its goals are hands of uniform postures of this arm.
            body = KatanaArm(0.0, space.step, (space.sensor_low, space.sensor_high),
                             variant=variant)
            tool_body = body.with_tool(p['tool_length'])
            explorer = GoalBabbling(body, strategy.exploration_rng(p['seed']), explore,
                                    model.act)
        self.core = ControllerCore(model, self.control, realtime=not self.lockstep,
                                   joint_names=self.joint_names, explorer=explorer,
                                   tool_body=tool_body,
                                   arm=KatanaArm(0.0, space.step,
                                                 (space.sensor_low, space.sensor_high),
                                                 variant=variant),
                                   tool_length=p['tool_length'])

        self._theta = None      # (positions, stamp_ns, received_s)
        self._hand = None       # (xyz, stamp_ns, received_s)
        self._babble = None     # pending babbling command
        self._target = None     # (xyz, stamp_ns, fresh)
        #: When each input last arrived (s, this node's clock), to name a stale one.
        self._received = {}
        self._last_cycle_ns = None
        self._last_hand_ns = None
        self._cycles = 0
        self.stopped_because = ''

        iface = self.control.interface
        if iface == 'velocity':
            self.command_pub = self.create_publisher('std_msgs/msg/Float64MultiArray',
                                                     p['velocity_controller'] + '/commands')
        elif iface == 'position':
            self.command_pub = self.create_publisher('std_msgs/msg/Float64MultiArray',
                                                     p['position_controller'] + '/commands')
        else:
            self.command_pub = self.create_publisher(
                'trajectory_msgs/msg/JointTrajectory',
                p['trajectory_controller'] + '/joint_trajectory')
        self.metrics_pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                                 'metrics')
        self.create_subscription('sensor_msgs/msg/JointState', 'joint_states',
                                 self.on_joint_states)
        self.create_subscription('geometry_msgs/msg/PointStamped', 'hand_position',
                                 self.on_hand)
        self.create_subscription('std_msgs/msg/Float64MultiArray', 'babble_commands',
                                 self.on_babble)
        self.create_subscription('geometry_msgs/msg/PointStamped', '/target_position',
                                 self.on_target)
        self.create_subscription('std_msgs/msg/String', '/experiment/phase', self.on_phase)
        self.create_timer(p['metrics_period_s'], self.publish_metrics)
        if not self.lockstep:
            # In lock-step the arm moves one period per command: nothing goes stale.
            self.create_timer(self.control.period_s, self.watch_inputs)
        if self.checkpoint:
            self.create_timer(p['checkpoint_period_s'], self.save)
        self.view = None
        if self.view_config.enabled:
            self._start_view(variant, space)
        if p['thread_priority']:
            # Last, so that every thread the middleware has started gets it.
            why_not = set_thread_priority(p['thread_priority'])
            if why_not:
                self.logger.warning(why_not)
            else:
                self.logger.info(f"SCHED_FIFO priority {p['thread_priority']}")

    def _start_view(self, variant, space):
        """Build the arm's scene, its marker publishers, the events it follows, its timers."""
        view = self.view_config
        arm = KatanaArm(0.0, space.step, (space.sensor_low, space.sensor_high),
                        variant=variant)
        self.view = ArmScene(arm, self.params['tool_length'], self.strategy.label,
                             self.strategy.colour)
        self._view_fresh = False
        self._learned_shown = None
        # Transient local, as the task's events and the arm's hands: a bag recorder that
        # this controller matches late still gets the stops' markers sent before.
        self.markers_pub = self.create_publisher('visualization_msgs/msg/MarkerArray',
                                                 'markers', depth=100, latched=True)
        self.learned_pub = None
        if self.strategy.learned_points is not None:
            self.learned_pub = self.create_publisher('visualization_msgs/msg/MarkerArray',
                                                     'learned_markers', depth=1, latched=True)
            if view.learned_period_s:
                self.create_timer(view.learned_period_s, self.publish_learned)
        self.create_subscription('diagnostic_msgs/msg/DiagnosticArray', '/experiment/events',
                                 self.on_event, depth=1000)
        if view.rate_hz:
            self.create_timer(1.0 / view.rate_hz, self.publish_live)

    def _load_or_build(self, model_config, space, rng):
        """Return the checkpoint's model if the file exists (and agrees), else a fresh one."""
        strategy, path = self.strategy, self.checkpoint
        name, group = strategy.name, strategy.group
        if not path or not os.path.exists(path):
            model = strategy.build(space, model_config, rng)
            where = (f'; it will be saved to {path}' if path else '; no checkpoint is kept')
            self.logger.info(f'{name}: a fresh model, {group}.* = '
                             f'{as_dict(model_config)}, step {space.step} rad{where}')
            return model
        # A corrupt or foreign file stops the node here, naming the file.
        model = load_checkpoint(path, expected_model=name, arm=self.arm_record,
                                **strategy.model_kwargs(rng))
        differences = config_differences(model_config, model.config, strategy.prefix)
        if model.space.step != space.step:
            differences.append(('step', space.step, model.space.step))
        elif any(not np.array_equal(v, model.space.to_arrays()[k])
                 for k, v in space.to_arrays().items()):
            differences.append(('the sensorimotor space (joint limits, workspace box)',
                                "this arm's", 'another'))
        said = '; '.join(f'{key}: declared {mine!r}, checkpoint {theirs!r}'
                         for key, mine, theirs in differences)
        if differences and not self.params['checkpoint_overrides']:
            raise CheckpointError(path, f'its model configuration differs from the declared '
                                        f"one ({said}); declare the checkpoint's values, "
                                        'or set checkpoint_overrides: true to keep them')
        if differences:
            self.logger.warning("checkpoint_overrides: keeping the checkpoint's "
                                f'configuration over the declared one ({said})')
        self.logger.info(f'{name} restored from {path} ({model.n_neurons} neurons), '
                         f'{group}.* = {as_dict(model.config)}, step {model.space.step} rad')
        return model

    # -- inputs ----------------------------------------------------------------------------

    def _drop(self, what, err):
        self.logger.warning(f'dropped a malformed {what} message: {err}',
                            throttle_duration_sec=2.0, throttle_key=what)

    def on_joint_states(self, msg):
        try:
            # By name, in any order, over controller.joints; other joints (fingers) ignored.
            theta = self.core.read_joints(list(msg.name), list(msg.position))
        except (JointSetMismatch, PostureError) as err:
            # Not a message to drop and forget: this arm is not to be driven as configured.
            self.logger.error(f'not moving the arm: {err}', throttle_duration_sec=5.0)
            return
        except JointStateError as err:
            return self._drop('joint_states', err)
        self._theta = (theta, stamp_ns(msg.header), self.now_s())
        self._received['joint_states'] = self._theta[2]
        self.try_cycle()

    def on_hand(self, msg):
        try:
            self._hand = (read_point(msg, 'hand_position'), stamp_ns(msg.header))
        except BadMessage as err:
            return self._drop('hand_position', err)
        self._received['hand_position'] = self.now_s()
        self.try_cycle()

    def on_babble(self, msg):
        try:
            self._babble = read_array(msg, len(self.joint_names), 'babble_commands', -1.0, 1.0)
        except BadMessage as err:
            return self._drop('babble_commands', err)
        self._received['babble_commands'] = self.now_s()
        self.try_cycle()

    def on_target(self, msg):
        try:
            self._target = (read_point(msg, 'target_position'), stamp_ns(msg.header), True)
        except BadMessage as err:
            return self._drop('target_position', err)
        self._received['/target_position'] = self.now_s()
        self.try_cycle()

    def on_phase(self, msg):
        phase = str(msg.data)
        try:
            changed = phase != self.core.phase
            self.core.set_phase(phase)
        except ValueError as err:
            return self._drop('/experiment/phase', err)
        if self.view is not None:
            self.view.set_phase(phase)
        if changed:
            # A babbling command or target of the other phase is stale now.
            if phase == 'reach':
                self._babble = None
                self._seed_trial()
            else:
                self._target = None
            self.publish_metrics()
        self.try_cycle()

    def on_event(self, msg):
        """Follow the reaching task's evaluations and stops, for the viewer's markers."""
        event = read_diagnostics(msg).get('reaching_task')
        if not event:
            return
        kind = event.get('event')
        try:
            if kind == 'start':
                self.view.start(int(event['step']), event['tool'] == 'True',
                                int(event['stops']))
                self._publish_markers(self.view.clear_shapes() + self.view.live_shapes())
                self.publish_learned(evaluation=True)
            elif kind == 'stop':
                target = [float(event[k]) for k in ('x', 'y', 'z')]
                self._publish_stops(self.view.stop(int(event['index']),
                                                   int(event['stamp_ns']), target))
            elif kind == 'end':
                self._publish_stops(self.view.settle())
                self._publish_markers(self.view.end() + self.view.live_shapes())
        except (KeyError, ValueError) as err:
            self._drop('/experiment/events', f'{event}: {err}')

    def _publish_markers(self, shapes, stamp=None):
        if stamp is None:
            stamp = self.view.latest[3] if self.view.latest is not None else 0
        self.markers_pub.publish(marker_array(self, shapes, self.view_config.frame_id,
                                              self.view_config.offset, stamp))

    def _publish_stops(self, stops):
        for stop in stops:
            self._publish_markers(self.view.stop_shapes(stop) + [self.view.label_shape()],
                                  stop.sample_ns)

    def publish_live(self):
        """Send the live markers, if the arm was seen since they were last sent."""
        if self._view_fresh:
            self._view_fresh = False
            self._publish_markers(self.view.live_shapes())

    def publish_learned(self, evaluation=False):
        """
        Send what the model learned: at an evaluation's start, or when it changed.

        :param evaluation: at an evaluation's start (sent whatever changed, its record
            names the evaluation).
        """
        if self.learned_pub is None:
            return
        model = self.core.model
        shown = (model.n_neurons, self.view.tool)
        if not evaluation and shown == self._learned_shown:
            return
        self._learned_shown = shown
        values = {'model': self.strategy.label, 'tool': self.view.tool,
                  'step': self.core.steps['babble'] + self.core.steps['tool']}
        if evaluation and self.view.evaluation is not None:
            values.update(step=self.view.evaluation['step'],
                          tool=self.view.evaluation['tool'], at='evaluation')
        else:
            values['at'] = 'babbling'
        layers = self.strategy.learned_points(model, self.view.arm)
        shapes = learned_shapes(layers, self.strategy.colour, self.view_config.max_points,
                                **values)
        stamp = self.view.latest[3] if self.view.latest is not None else 0
        self.learned_pub.publish(marker_array(self, shapes, self.view_config.frame_id,
                                              self.view_config.offset, stamp))

    def _seed_trial(self):
        """Give the model the generator of this trial, as the harness's evaluation draws."""
        core = self.core
        steps = core.steps['babble'] + core.steps['tool']
        self.strategy.seed_trial(core.model, self.params['seed'], steps, core.tool_on)

    # -- the cycle -------------------------------------------------------------------------

    def _state(self):
        """Return ``(theta, x_hand, stamp)`` if a fresh, consistent state is at hand."""
        if self._theta is None or self._hand is None:
            return None
        theta, stamp, received_s = self._theta
        if self.now_s() - received_s > self.control.timeout_s and not self.lockstep:
            self.logger.warning('no fresh joint_states: waiting for the arm',
                                throttle_duration_sec=5.0)
            return None
        if self._last_cycle_ns is not None and stamp <= self._last_cycle_ns:
            return None
        hand, hand_stamp = self._hand
        if self.lockstep and hand_stamp != stamp:
            return None
        if not self.lockstep and self._last_hand_ns is not None and \
                hand_stamp <= self._last_hand_ns:
            # The arm's new state came before its new hand: a cycle now would pair this
            # posture with the last period's hand, so every law and reward would be
            # learned one period out of step. Wait for the hand.
            return None
        if not self.lockstep and abs(hand_stamp - stamp) > self._sync_ns:
            self.logger.warning('hand_position and joint_states are out of sync: waiting',
                                throttle_duration_sec=5.0)
            return None
        return theta, hand, stamp, hand_stamp

    def try_cycle(self):
        """Run a cycle if its inputs are there; an exception in it stops the arm first."""
        try:
            self._cycle()
        except Exception as err:
            self._step_failed = True
            self.logger.error(f'the control step raised {type(err).__name__}: {err}; '
                              'stopping the arm')
            self.stop_arm('the control step raised')
            raise

    def _cycle(self):
        phase = self.core.phase
        if phase is None:
            return
        go = '/target_position' if phase == 'reach' else 'babble_commands'
        if phase == 'reach':
            if self._target is None or not self._target[2]:
                return
        elif self._babble is None:
            return
        if not self.lockstep and \
                self.now_s() - self._received.get(go, -np.inf) > self.control.timeout_s:
            return  # the babbling or the task went quiet: watch_inputs stops the arm
        state = self._state()
        if state is None:
            return
        theta, hand, stamp, hand_stamp = state
        if not self.lockstep and self._last_cycle_ns is not None and \
                stamp - self._last_cycle_ns > self._gap_ns:
            # In lock-step the stamps jump over an evaluation, after which the arm is
            # put back where it was; in real time a gap breaks the sample stream.
            self.core.model.reset()
        # In lock-step each babbling command or target is one tick, used once. In real
        # time every new state of the arm is a cycle, with the latest command or target
        # (while fresh): the arm applies the command until the next one anyway, and a
        # state with no cycle would let it move two steps where the model learns one.
        if phase == 'reach':
            target, target_stamp, _ = self._target
            if self.lockstep and target_stamp != stamp:
                return
            command = self.core.step(theta, hand, x_target=target)
            self._target = (target, target_stamp, not self.lockstep)
        else:
            command = self.core.step(theta, hand, babble=self._babble)
            if self.lockstep:
                self._babble = None
        self._last_cycle_ns = stamp
        self._last_hand_ns = hand_stamp
        self._cycles += 1
        self.publish_command(theta, command, stamp)
        if self.view is not None:
            target = self._target[0] if phase == 'reach' else None
            self._publish_stops(self.view.sample(theta, hand, stamp, target))
            self._view_fresh = True

    def publish_command(self, theta, command, stamp):
        """Send ``command`` (joint steps) from posture ``theta``, guarded, on the interface."""
        iface = self.control.interface
        now = self.now_s()
        if iface == 'velocity':
            # In real time the arm has run on under the last command since ``theta``.
            age = 0.0 if self.lockstep else min(now - stamp * 1e-9, self.control.timeout_s)
            self.command_pub.publish(make_float_array(
                self, self.core.to_velocity(theta, command, age)))
        elif iface == 'position':
            self.command_pub.publish(make_float_array(self,
                                                      self.core.to_position(theta, command)))
        else:
            self._publish_trajectory(*self.core.to_trajectory(theta, command))
        self.core.sent(now)
        self.stopped_because = ''

    def _publish_trajectory(self, goal, horizon):
        traj_cls = self.message_type('trajectory_msgs/msg/JointTrajectory')
        point_cls = self.message_type('trajectory_msgs/msg/JointTrajectoryPoint')
        duration_cls = self.message_type('builtin_interfaces/msg/Duration')
        point = point_cls(positions=[float(v) for v in goal], velocities=[], accelerations=[],
                          effort=[], time_from_start=duration_cls(
                              sec=int(horizon), nanosec=int((horizon % 1.0) * 1e9)))
        self.command_pub.publish(traj_cls(joint_names=list(self.core.joints.controller_joints),
                                          points=[point]))

    # -- stopping ----------------------------------------------------------------------------

    def stop_arm(self, why):
        """
        Command the arm to stop (zero velocity, or hold the posture), if this node moved it.

        :return: whether a stop was sent.
        """
        if not self.core.has_sent:
            return False
        theta = self._theta[0] if self._theta is not None else None
        stop = self.core.stop(theta)
        if stop is None:
            return False
        if self.control.interface == 'trajectory':
            self._publish_trajectory(stop, self.control.trajectory_horizon_s)
        else:
            self.command_pub.publish(make_float_array(self, stop))
        self.core.sent(self.now_s(), stop=True)
        self.stopped_because = why
        return True

    def watch_inputs(self):
        """Stop the arm when no command could be sent for the input timeout (real time)."""
        now = self.now_s()
        if not self.core.stop_due(now):
            return
        needed = ('joint_states', 'hand_position',
                  '/target_position' if self.core.phase == 'reach' else 'babble_commands')
        ages = ', '.join(f'{name} {now - self._received[name]:.3f} s ago'
                         if name in self._received else f'no {name} yet' for name in needed)
        why = (f'no command for {self.control.timeout_s:g} s (controller.input_timeout_s): '
               f'stale inputs (last {ages})')
        self.stop_arm(why)
        self.logger.warning(f'stopped the arm: {why}', throttle_duration_sec=5.0)

    # -- reporting and checkpoints ---------------------------------------------------------

    def publish_metrics(self):
        model = self.core.model
        ns = self._theta[1] if self._theta is not None else 0
        self.metrics_pub.publish(make_diagnostics(self, ns, model.name, {
            'neurons': model.n_neurons, 'phase': self.core.phase,
            'babble_steps': self.core.steps['babble'] + self.core.steps['tool'],
            'reach_steps': self.core.steps['reach'], 'cycles': self._cycles,
            'stopped': self.stopped_because, 'refused_arm': self.core.refusal,
            'workspace_holds': self.core.workspace_holds,
            'last_workspace_hold': self.core.last_workspace_hold}))

    def save(self):
        """Save the model to the checkpoint, if there is one and the node runs soundly."""
        if self.checkpoint and self.started and not self._step_failed:
            save_checkpoint(self.checkpoint, self.core.model, arm=self.arm_record)

    def destroy_node(self):
        """Stop the arm, save the model, release the node (what every way out goes through)."""
        try:
            if not self._destroyed:
                try:
                    if self.stop_arm('shutting down'):
                        self.logger.info('shutting down: the arm was commanded to stop')
                except Exception as err:  # the middleware may be going: say so, go on
                    self.logger.error(f'could not command the arm to stop at shutdown: {err}')
                self.save()
        finally:
            super().destroy_node()


def controller_class(strategy):
    """Return the node class of ``strategy``'s controller (built without arguments)."""
    def __init__(self):
        ControllerNode.__init__(self, strategy)
    return type(f'{strategy.name}Controller', (ControllerNode,),
                {'__init__': __init__, '__doc__': f'The {strategy.name} controller node.'})


def main(args=None, strategy=None):
    """
    Run the controller of ``strategy`` (a :class:`~katana_sm.core.strategies.strategy.Strategy`).

    :param args: the command line (``sys.argv`` when None).
    """
    if strategy is None:
        known = ', '.join(f'{s.executable}' for s in STRATEGIES)
        raise SystemExit(f'katana_sm.nodes.controller: name a strategy: run one of {known} '
                         '(ros2 run katana_sm <it>, or katana_sm.nodes.controller:<it>)')
    run(controller_class(strategy), args)


def __getattr__(name):
    """
    Return the entry point of a strategy's controller: ``controller.dsm_controller(args)``.

    ``setup.py``'s console scripts and the launcher name them so
    (``katana_sm.nodes.controller:dsm_controller``).
    """
    try:
        strategy = by_executable(name)
    except UnknownStrategy:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}') from None

    def entry_point(args=None):
        main(args, strategy)
    entry_point.__name__ = entry_point.__qualname__ = name
    entry_point.__doc__ = f'Run the {strategy.name} controller (``ros2 run katana_sm {name}``).'
    return entry_point
