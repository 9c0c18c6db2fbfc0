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
``reaching_task``: the experiment's conductor (the protocol of SPEC, as the harness runs it).

It publishes ``/experiment/phase`` (``babble``, ``reach``, ``tool``) and, while
reaching, ``/target_position`` (``geometry_msgs/PointStamped`` in
``base_link``); it announces each evaluation's start, each stop's end and the
evaluation's end on ``/experiment/events`` (``diagnostic_msgs/DiagnosticArray``,
for the recorder and for bag analysis).

The schedule is the harness's: an evaluation before babbling, every
``eval.every`` babbling steps and at the end; at ``tool.at_step`` one last
evaluation without the tool, the tool (phase ``tool``), an evaluation with it;
babbling goes on with the tool on. The task (targets, stops) is built from
``seed`` exactly as the harness builds it.

In ``mode: lockstep`` the conductor waits, after each babbling tick or target,
until every arm's ``joint_states`` is newer (the arms stepped); after a phase
change it also waits until every controller reports the new phase on its
``metrics``. In ``mode: realtime`` it advances one iteration every
``1 / rate_hz`` seconds instead. At start it logs the schedule in control
periods and, in real time, how long it takes (:func:`katana_sm.core.protocol.schedule`):
the paper's, 262,000 periods, is 10.4 hours at a Katana stack's 7 Hz.

``targets: ball`` (real time only) takes the targets from a camera tracker's ball
on ``/target_position`` instead of publishing the sequence: the schedule is the
same (iterations, stops), and each stop is measured at the ball's latest position,
if it was seen within ``ball_timeout_s``; a stop without a ball is skipped with a
warning. With ``workspace.enabled`` (a lab's workspace, as the controllers keep it:
:class:`katana_sm.core.workspace.WorkspaceConfig`) the sequence is recorded from an
exploration that stays within it, so that every stop can be reached without
leaving it (:func:`katana_sm.core.protocol.build_tasks`).

``wait_for_nodes`` (node names, default none) holds the start until each named node
subscribes to the events and to every arm's ``hand_position`` and ``metrics`` that is
published: ``katana-sm launch --record`` names its recorder, ``katana_sm_recorder``, so
that the bag holds the first evaluation whole (a recorder that discovers a topic late
misses what was sent before).
"""

from katana_sm.core.config import check, check_choice, check_range, ConfigError
from katana_sm.core.katana import JOINT_NAMES
from katana_sm.core.protocol import (build_tasks, duration_s, evaluates_at, ProtocolConfig,
                                     schedule)
from katana_sm.core.strategies import STRATEGIES
from katana_sm.core.workspace import Workspace, WorkspaceConfig
from katana_sm.ros import params
from katana_sm.ros.interface import Node, run, shutdown
from katana_sm.ros.messages import (BadMessage, make_diagnostics, make_point, read_diagnostics,
                                    read_joint_positions, read_point, stamp_ns)
import numpy as np

#: Where the targets come from: the recorded sequence, or a tracker's ball.
TARGETS = ('sequence', 'ball')


class ReachingTask(Node):
    """The conductor node."""

    def __init__(self):
        super().__init__('reaching_task')
        defaults = ProtocolConfig()
        p = self.declare_parameters({
            'seed': defaults.seed, 'steps': defaults.steps, 'mode': 'realtime',
            'rate_hz': 100.0, 'arms': [s.namespace for s in STRATEGIES],
            'frame_id': 'base_link',
            'start_delay_s': 1.0, 'exit_when_done': False, 'stall_warning_s': 5.0,
            'targets': 'sequence', 'ball_timeout_s': 0.5, 'wait_for_nodes': []})
        groups = {name: self.declare_config(getattr(defaults, name), name + '.')
                  for name in ('eval', 'babble', 'arm')}
        # A ROS parameter cannot be None: tool.target_scale 0 means "the reach ratio".
        tool = self.declare_parameters({'tool.length': defaults.tool.length,
                                        'tool.at_step': defaults.tool.at_step,
                                        'tool.target_scale': 0.0})
        groups['tool'] = params.apply_values(defaults.tool, {
            'tool.length': tool['tool.length'], 'tool.at_step': tool['tool.at_step'],
            'tool.target_scale': tool['tool.target_scale'] or None}, 'tool.')
        self.workspace = self.declare_config(WorkspaceConfig(), 'workspace.')
        check_choice('mode', p['mode'], ('lockstep', 'realtime'))
        check_range('rate_hz', p['rate_hz'], 0.0, 10_000.0, low_open=True)
        check('arms', len(p['arms']) > 0, 'needs at least one arm namespace')
        check_choice('targets', p['targets'], TARGETS)
        check('targets', p['targets'] != 'ball' or p['mode'] == 'realtime',
              'ball needs mode realtime: a ball moves on its own clock')
        check_range('ball_timeout_s', p['ball_timeout_s'], 0.0, 3600.0, low_open=True)
        if groups['eval'].protocol != 'continuous':
            raise ConfigError('eval.protocol', 'the node graph runs the continuous task only')
        self.config = ProtocolConfig(
            seed=p['seed'], steps=p['steps'], eval=groups['eval'], tool=groups['tool'],
            babble=groups['babble'], arm=groups['arm'])
        self.params = p
        self.lockstep = p['mode'] == 'lockstep'
        self.ball = p['targets'] == 'ball'
        self.arms = [a.rstrip('/') for a in p['arms']]
        self.tasks = self._build_tasks()
        self.logger.info(self.describe_schedule())
        self._ball = None  # (xyz, received_s)
        self._measured_now = set()  # the iterations the running evaluation measures

        self.phase_pub = self.create_publisher('std_msgs/msg/String', '/experiment/phase')
        if self.ball:
            self.target_pub = None
            self.create_subscription('geometry_msgs/msg/PointStamped', '/target_position',
                                     self.on_ball)
        else:
            self.target_pub = self.create_publisher('geometry_msgs/msg/PointStamped',
                                                    '/target_position')
        # Transient local: a recorder whose reader this publisher matches late (discovery
        # is pairwise; the start waits only for the graph to show the reader) still gets
        # the events sent before, if it reads them so, as a bag recorder does.
        self.event_pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray',
                                               '/experiment/events', depth=1000, latched=True)
        self._stamps = {}
        self._phases = {}
        for arm in self.arms:
            self.create_subscription('sensor_msgs/msg/JointState', arm + '/joint_states',
                                     lambda m, arm=arm: self.on_joint_states(arm, m))
            self.create_subscription('diagnostic_msgs/msg/DiagnosticArray', arm + '/metrics',
                                     lambda m, arm=arm: self.on_metrics(arm, m))
        self.phase = None
        self.done = False
        self._started_s = self.now_s()
        self._waiting_since = self.now_s()
        self._wait = None
        self._wait_tick = False
        self._plan = self.protocol()
        self._advance()
        period = 1.0 / p['rate_hz'] if not self.lockstep else 0.05
        self.create_timer(period, self.on_timer)

    def _build_tasks(self):
        config = self.config
        streams = np.random.SeedSequence(config.seed).spawn(5)
        arm = config.arm.body(config.tool.length)
        try:
            return build_tasks(config, arm, arm.with_tool(config.tool.length),
                               np.random.default_rng(streams[1]),
                               np.random.default_rng(streams[2]), workspace=self.workspace)
        except ValueError as err:
            if not self.workspace.enabled:
                raise
            # The exploration starts where every evaluation does, the mid-range posture.
            mid = arm.mid_posture()
            broken = Workspace(self.workspace, arm).describe(mid)
            raise ConfigError('workspace', f'the task cannot be recorded within it: {err} '
                              f'(the mid-range posture {mid.round(4).tolist()} '
                              f'rad breaks: {broken})') from None

    def describe_schedule(self):
        """Say what the protocol runs and, in real time, how long it takes."""
        runs = schedule(self.config)
        text = (f"protocol: {runs['babbling_steps']} babbling steps and {runs['evaluations']} "
                f'evaluations of {self.config.eval.iterations} iterations, '
                f"{runs['periods']} periods")
        if self.lockstep:
            return text
        hours = duration_s(self.config, self.params['rate_hz']) / 3600.0
        return text + f" ({hours:.2f} h at {self.params['rate_hz']:g} Hz)"

    # -- inputs -----------------------------------------------------------------------------

    def on_joint_states(self, arm, msg):
        try:
            read_joint_positions(msg, JOINT_NAMES)
        except BadMessage as err:
            self.logger.warning(f'dropped malformed joint_states of {arm}: {err}',
                                throttle_duration_sec=2.0, throttle_key=arm)
            return
        self._stamps[arm] = max(self._stamps.get(arm, -1), stamp_ns(msg.header))
        self._advance()

    def on_ball(self, msg):
        try:
            self._ball = (read_point(msg, 'target_position'), self.now_s())
        except BadMessage as err:
            self.logger.warning(f'dropped a malformed ball position: {err}',
                                throttle_duration_sec=2.0, throttle_key='ball')

    def on_metrics(self, arm, msg):
        for values in read_diagnostics(msg).values():
            if 'phase' in values:
                self._phases[arm] = values['phase']
        self._advance()

    def on_timer(self):
        if not self.lockstep:
            self._wait_tick = True
        self._advance()
        if self._wait is not None and self.now_s() - self._waiting_since > \
                self.params['stall_warning_s']:
            behind = [a for a in self.arms if not self._ready_arm(a)]
            if self._wait[0] == 'start':
                behind += self._unheard()
            self.logger.warning(f'waiting for {behind or "the start delay"} '
                                f'({self._wait[0]})', throttle_duration_sec=5.0)

    # -- waiting ----------------------------------------------------------------------------

    def _barrier(self):
        return min(self._stamps.get(a, -1) for a in self.arms)

    def _ready_arm(self, arm):
        kind, arg = self._wait
        if kind in ('step', 'phase'):
            fresh = self._stamps.get(arm, -1) > arg['after'] if self.lockstep else True
            if kind == 'phase':
                return fresh and self._phases.get(arm) == arg['phase']
            return fresh
        if kind == 'start':
            return arm in self._stamps and arm in self._phases
        return True

    def _unheard(self):
        """
        Return the ``wait_for_nodes`` not yet subscribed to what the analysis reads.

        That is, of the events (this node's) and each arm's topics, those that have a
        publisher: a bag recorder started with the graph must hear the first evaluation
        whole.
        """
        wanted = set(self.params['wait_for_nodes'])
        if not wanted:
            return []
        topics = ['/experiment/events'] + [f'{arm}/{name}' for arm in self.arms
                                           for name in ('hand_position', 'metrics')]
        missing = set()
        for topic in topics:
            if self.ros_node.count_publishers(topic):
                heard = {info.node_name for info in
                         self.ros_node.get_subscriptions_info_by_topic(topic)}
                missing |= wanted - heard
        return sorted(missing)

    def _satisfied(self):
        kind, arg = self._wait
        if kind == 'delay':
            return self.now_s() >= arg
        if kind == 'step' and not self.lockstep:
            if self._wait_tick:
                self._wait_tick = False
                return True
            return False
        ready = all(self._ready_arm(a) for a in self.arms)
        # The graph is asked about the named nodes only once the arms are there.
        return ready and not (kind == 'start' and self._unheard())

    def _advance(self):
        while not self.done:
            if self._wait is not None and not self._satisfied():
                return
            try:
                self._wait = next(self._plan)
                self._waiting_since = self.now_s()
            except StopIteration:
                self.done = True
                self._wait = None
                self.logger.info('protocol done')
                if self.params['exit_when_done']:
                    shutdown()
                return

    # -- the protocol -------------------------------------------------------------------------

    def _stamp(self):
        return self._barrier() if self.lockstep else int(self.now_s() * 1e9)

    def set_phase(self, phase):
        """Publish a phase change and wait until every arm and controller follows it."""
        after = self._barrier()
        self.phase = phase
        self.phase_pub.publish(self.message_type('std_msgs/msg/String')(data=phase))
        yield ('phase', {'phase': phase, 'after': after})

    def tick(self):
        """One babbling step: repeat the phase (the babbling node's tick), wait for the arms."""
        after = self._barrier()
        self.phase_pub.publish(self.message_type('std_msgs/msg/String')(data=self.phase))
        yield ('step', {'after': after})

    def event(self, name, values):
        values = dict(values, event=name)
        self.event_pub.publish(make_diagnostics(self, self._stamp(), 'reaching_task', values))

    def evaluate(self, step, tool):
        task = self.tasks['continuous_tool' if tool else 'continuous']
        measured = set(task.measure_indices(self.config.eval.measure).tolist())
        self._measured_now = measured
        yield from self.set_phase('reach')
        self.event('start', {'step': step, 'tool': tool, 'stops': task.n_stops,
                             'iterations': task.n_iterations})
        stop = 0
        for t, target in enumerate(task.targets):
            stamp = self._stamp()
            if self.ball:
                target = self._fresh_ball(step, t)
            else:
                self.target_pub.publish(make_point(self, target, stamp,
                                                   self.params['frame_id']))
            if t in measured and target is not None:
                self.event('stop', {'index': stop, 'iteration': t, 'stamp_ns': stamp,
                                    'x': repr(float(target[0])), 'y': repr(float(target[1])),
                                    'z': repr(float(target[2]))})
                stop += 1
            yield ('step', {'after': stamp})
        self.event('end', {'step': step, 'tool': tool})

    def _fresh_ball(self, step, iteration):
        """Return the ball's position if seen within ``ball_timeout_s``, else None (warned)."""
        if self._ball is not None and \
                self.now_s() - self._ball[1] <= self.params['ball_timeout_s']:
            return self._ball[0]
        if iteration in self._measured_now:
            seen = ('never seen' if self._ball is None
                    else f'last seen {self.now_s() - self._ball[1]:.2f} s ago')
            self.logger.warning(f'evaluation at step {step}: a stop at iteration {iteration} '
                                f'skipped: the ball was {seen} (ball_timeout_s '
                                f"{self.params['ball_timeout_s']:g})")
        return None

    def protocol(self):
        config = self.config
        yield ('start', None)
        yield ('delay', self.now_s() + self.params['start_delay_s'])
        tool_on = False
        yield from self.set_phase('babble')
        for step in range(config.steps + 1):
            if config.has_tool and step == config.tool.at_step:
                yield from self.evaluate(step, False)
                tool_on = True
                yield from self.set_phase('tool')
                yield from self.evaluate(step, True)
                yield from self.set_phase('tool')
            elif evaluates_at(config, step):
                yield from self.evaluate(step, tool_on)
                yield from self.set_phase('tool' if tool_on else 'babble')
            if step == config.steps:
                break
            yield from self.tick()


def main(args=None):
    run(ReachingTask, args)


if __name__ == '__main__':
    main()
