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
joint_states -> command latency through a DSM controller with 10^4 neurons per layer, on rclpy.

A DSM model is filled with 10^4 prototypes per layer along a random walk of the
Katana (laws: the true Jacobian columns there), saved as a checkpoint, and a
``dsm_controller`` process starts from it in real time, phase ``reach``. This
process plays the arm at 100 Hz on rclpy: each period it sends a target, a hand
position and then a ``joint_states``, and times how long the controller's command
takes to come back (publish of ``joint_states`` to the command's callback here).
Beside it, in the same run and at the same 100 Hz:

- the raw rclpy round trip: a ``JointState`` to an echo process on plain rclpy and back
  (the loopback profile, our executor and publication mode), the baseline;
- the same through an echo *node* on our interface (``joint_states`` in, a
  Float64MultiArray on the command topic out), i.e. everything but the model;
- the model's own cycle in this process (``ControllerCore.step`` in ``reach``);
- the controller's and the raw round trips again with every core kept busy, under
  normal scheduling and then under SCHED_FIFO (the controller's ``thread_priority``).

All processes use a domain id private to this run and the loopback configuration.
Where rclpy cannot be imported the module says so in one row and measures nothing.
"""

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.checkpoint import save_checkpoint
from katana_sm.core.controller import ControllerCore
from katana_sm.core.dsm import DynamicSensoryMotor
from katana_sm.core.katana import arm_record, DEFAULT_VARIANT, JOINT_NAMES, KatanaArm
from katana_sm.experiments.katana import KatanaExperimentConfig
from katana_sm.ros import dds_config, interface
from katana_sm.ros.launcher import NodeSpec
from katana_sm.ros.realtime import set_thread_priority
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMESPACE = '/bench'
NEURONS_PER_LAYER = 10_000
RATE_HZ = 100.0
#: Offset from the other benchmarks' and the tests' domain ids, so runs never meet.
DOMAIN_OFFSET = 33
#: A reachable target in front of the arm (m, base_link).
TARGET_M = (0.35, 0.10, 0.30)


def _row(case, value, unit='ms', baseline=None, target=None):
    return {'benchmark': 'latency', 'case': case, 'value': value, 'unit': unit,
            'baseline': baseline, 'target': target}


# -- the model ------------------------------------------------------------------------


def build_model(neurons_per_layer=NEURONS_PER_LAYER, seed=0):
    """
    Return a DSM whose every layer holds ``neurons_per_layer`` prototypes along a walk.

    The laws are the true Jacobian columns at the prototypes (normalised units per
    step), so the model reaches sensibly and its winner search is the real one.

    :return: ``(model, walk)``, the walk's postures in rad.
    """
    arm = KatanaArm()
    config = KatanaExperimentConfig()
    model = DynamicSensoryMotor(arm.space, config.dsm)
    babbling = RandomBabbling(arm.space, np.random.default_rng(seed), config.babble)
    theta = arm.mid_posture()
    walk = np.empty((neurons_per_layer, arm.n_joints))
    for k in range(neurons_per_layer):
        walk[k] = theta
        theta = arm.step(theta, babbling.command(theta))
    jacobians = arm.jacobian(walk)  # (k, m, n) in m per rad
    state = model.state_dict()
    for i in range(arm.n_joints):
        state[f'layer{i}/prototypes'] = arm.space.normalise_joints(walk)
        state[f'layer{i}/laws'] = jacobians[:, :, i] * arm.space.step / arm.space.sensor_scale
        state[f'layer{i}/counts'] = np.ones(neurons_per_layer)
    return DynamicSensoryMotor.from_state_dict(state), walk


def write_checkpoint(path, model):
    """
    Save ``model`` as the controller's checkpoint: recording the arm it is for.

    The controller refuses a checkpoint of another arm, or of none (the Katana's
    default variant and joint convention, as the controller is started here).
    """
    save_checkpoint(path, model, arm=arm_record(DEFAULT_VARIANT))


def model_cycle_ms(model, postures):
    """
    Time one reach cycle of the model at each posture, in this process.

    :return: ``(wall_ms, cpu_ms)``; CPU time (this thread's) tells the model's own cost
        from the time other processes took the core away.
    """
    core = ControllerCore(model)
    core.set_phase('reach')
    arm = KatanaArm()
    postures = np.concatenate([postures[:20], postures])
    wall, cpu = [], []
    for theta in postures:
        hand = arm.forward(theta)
        start, start_cpu = time.perf_counter_ns(), time.thread_time_ns()
        core.step(theta, hand, x_target=np.asarray(TARGET_M))
        cpu.append((time.thread_time_ns() - start_cpu) * 1e-6)
        wall.append((time.perf_counter_ns() - start) * 1e-6)
    return np.array(wall[20:]), np.array(cpu[20:])


# -- the echoes -----------------------------------------------------------------------


class EchoNode(interface.Node):
    """On our interface: every ``joint_states`` goes back as positions on the command topic."""

    def __init__(self):
        super().__init__('latency_echo')
        self.array = self.message_type('std_msgs/msg/Float64MultiArray')
        self.pub = self.create_publisher(self.array, 'forward_velocity_controller/commands')
        self.create_subscription('sensor_msgs/msg/JointState', 'joint_states', self.on_state)

    def on_state(self, msg):
        self.pub.publish(self.array(data=list(msg.position)))


def raw_echo_main(priority=0):
    """Echo on plain rclpy: every JointState on /bench/ping goes back on /bench/pong."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    dds_config.apply_to_this_process()
    os.environ.setdefault(interface.PUBLICATION_MODE_ENV, 'SYNCHRONOUS')
    rclpy.init()
    node = Node('bench_echo')
    pong = node.create_publisher(JointState, '/bench/pong', 10)
    node.create_subscription(JointState, '/bench/ping', pong.publish, 10)
    executor = interface.make_executor()
    executor.add_node(node)
    if priority:
        set_thread_priority(priority)
    try:
        # spin_once in a loop, as our interface does (EventsExecutor.spin() did not
        # deliver here, nor return on SIGTERM).
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()


# -- this process's side -------------------------------------------------------------


class PeerFailed(RuntimeError):
    """A node process this side measures never matched (its log says why)."""


class Side:
    """This process on rclpy: publishers, one answer topic, our executor."""

    def __init__(self, answer_type, answer_topic):
        import rclpy
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions
        dds_config.apply_to_this_process()
        os.environ.setdefault(interface.PUBLICATION_MODE_ENV, 'SYNCHRONOUS')
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        self.rclpy = rclpy
        self.node = Node('bench_side')
        self.executor = interface.make_executor()
        self.executor.add_node(self.node)
        self.answered = threading.Event()
        self.answers = self.node.create_subscription(answer_type, answer_topic,
                                                     lambda m: self.answered.set(), 10)

    def publisher(self, msg_type, topic):
        return self.node.create_publisher(msg_type, topic, 10)

    def wait_matched(self, publisher, process, timeout_s=60.0, answers=True):
        end = time.monotonic() + timeout_s
        while publisher.get_subscription_count() < 1 or (
                answers and self.answers.get_publisher_count() < 1):
            if process.poll() is not None:
                raise PeerFailed(f'the peer process exited with {process.returncode} '
                                 'before it matched')
            if time.monotonic() > end:
                raise PeerFailed(f'the peer process did not match within {timeout_s:g} s')
            self.executor.spin_once(timeout_sec=0.02)

    def paced_ms(self, send, seconds, prepare=None, warmup=50, timeout_s=0.2):
        """
        Every 1/RATE_HZ s call ``send()`` and time the answer.

        :param prepare: called after each answer (or timeout), well before the next send.
        :return: ``(latencies_ms, lost)``; the first ``warmup`` answers are left out.
        """
        period = 1.0 / RATE_HZ
        times, lost = [], 0
        next_s = time.perf_counter()
        for k in range(warmup + int(seconds * RATE_HZ)):
            next_s += period
            self.answered.clear()
            start = time.perf_counter_ns()
            send()
            end = time.perf_counter() + timeout_s
            while not self.answered.is_set() and time.perf_counter() < end:
                self.executor.spin_once(timeout_sec=end - time.perf_counter())
            if k >= warmup:
                if self.answered.is_set():
                    times.append((time.perf_counter_ns() - start) * 1e-6)
                else:
                    lost += 1
            if prepare is not None:
                prepare()
            time.sleep(max(0.0, next_s - time.perf_counter()))
            self.executor.spin_once(timeout_sec=0.0)  # a late answer must not count next
        return np.array(times), lost

    def set_priority(self, priority):
        """Run this process (the arm's side) under SCHED_FIFO, as a ros2_control driver."""
        if priority:
            why_not = set_thread_priority(priority)
            if why_not:
                raise RuntimeError(why_not)

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def _joint_state(theta):
    from sensor_msgs.msg import JointState
    msg = JointState(name=list(JOINT_NAMES), position=[float(v) for v in theta],
                     velocity=[0.0] * 4)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
    return msg


def stop_process(process):
    """Stop a node process group with SIGINT, killing it after 30 s."""
    try:
        os.killpg(process.pid, signal.SIGINT)
        process.wait(timeout=30)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        process.kill()
        process.wait()


def measure_raw(env, seconds, log, priority=0):
    """Time the raw rclpy round trip: JointState to the echo process and back (ms)."""
    from sensor_msgs.msg import JointState
    echo = subprocess.Popen([sys.executable, '-m', 'benchmarks.bench_latency', '--echo',
                             str(priority)], env=env, cwd=ROOT, stdout=log,
                            stderr=subprocess.STDOUT, process_group=0)
    side = Side(JointState, '/bench/pong')
    try:
        ping = side.publisher(JointState, '/bench/ping')
        side.wait_matched(ping, echo)
        side.set_priority(priority)
        theta = KatanaArm().mid_posture()
        return side.paced_ms(lambda: ping.publish(_joint_state(theta)), seconds)
    finally:
        side.close()
        stop_process(echo)
        set_thread_priority(0)


def measure_node(spec, env, seconds, log, reach=False, priority=0):
    """
    Time joint_states -> command through the node ``spec`` (a controller if ``reach``).

    :param priority: SCHED_FIFO priority of this process while it measures (0: none).
    """
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, String
    node = subprocess.Popen(spec.command(), env=env, cwd=ROOT, stdout=log,
                            stderr=subprocess.STDOUT, process_group=0)
    side = Side(Float64MultiArray, NAMESPACE + '/forward_velocity_controller/commands')
    try:
        states = side.publisher(JointState, NAMESPACE + '/joint_states')
        hand = side.publisher(PointStamped, NAMESPACE + '/hand_position')
        target = side.publisher(PointStamped, '/target_position')
        phase = side.publisher(String, '/experiment/phase')
        side.wait_matched(states, node)
        side.set_priority(priority)
        arm = KatanaArm()
        theta = arm.mid_posture()
        x_hand = arm.forward(theta)
        if reach:
            for publisher in (hand, target, phase):
                side.wait_matched(publisher, node, answers=False)
            phase.publish(String(data='reach'))

        def prepare():
            # The period's target and hand go out early: the cycle then starts on the
            # joint_states alone (a controller in reach cycles on a new state once it
            # has a new target), which is the latency asked for.
            stamp = divmod(time.time_ns(), 10**9)
            for publisher, xyz in ((target, TARGET_M), (hand, x_hand)):
                msg = PointStamped()
                msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
                msg.header.frame_id = 'base_link'
                msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
                publisher.publish(msg)

        if reach:
            prepare()
        return side.paced_ms(lambda: states.publish(_joint_state(theta)), seconds,
                             prepare if reach else None)
    finally:
        side.close()
        stop_process(node)
        set_thread_priority(0)


def _controller(checkpoint, priority=0):
    return NodeSpec('katana_sm.nodes.controller:dsm_controller', namespace=NAMESPACE,
                    parameters=(('mode', 'realtime'), ('checkpoint', checkpoint),
                                ('checkpoint_period_s', 1e5), ('thread_priority', priority)))


def measure_loaded(checkpoint, env, seconds, log, priority=50):
    """
    Time the controller's and the raw round trips with every core kept busy.

    ``2 * cores`` busy processes run meanwhile. Each round trip is measured under
    normal scheduling, then with SCHED_FIFO ``priority`` at both ends (the
    controller's ``thread_priority`` parameter; this process as a ros2_control
    driver would run), if this machine allows it.
    """
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            for _ in range(2 * (os.cpu_count() or 1))]
    rows = []
    try:
        time.sleep(1.0)
        load = f'{len(hogs)} busy processes'
        raw, raw_lost = measure_raw(env, seconds, log)
        ctrl, ctrl_lost = measure_node(_controller(checkpoint), env, seconds, log, reach=True)
        rows += _stats(f'joint_states -> command, {load}', ctrl, ctrl_lost, raw,
                       (None, '<= 5'))
        rows += _stats(f'raw rclpy JointState round trip, {load}', raw, raw_lost)
        why_not = set_thread_priority(priority)
        set_thread_priority(0)
        if why_not:
            rows.append(_row('SCHED_FIFO not measured', why_not, unit=''))
            return rows
        raw, raw_lost = measure_raw(env, seconds, log, priority)
        ctrl, ctrl_lost = measure_node(_controller(checkpoint, priority), env, seconds, log,
                                       reach=True, priority=priority)
        rows += _stats(f'joint_states -> command, {load}, SCHED_FIFO {priority}', ctrl,
                       ctrl_lost, raw, (None, '<= 5'))
        rows += _stats(f'raw rclpy JointState round trip, {load}, SCHED_FIFO {priority}',
                       raw, raw_lost)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    return rows


def child_env(domain_id):
    """Return the environment of a benchmark's child process: loopback, ``domain_id``."""
    env = {k: v for k, v in os.environ.items() if k != dds_config.RANGE_ENV}
    env = dds_config.process_environment(env)
    env.update(PYTHONPATH=ROOT, ROS_DOMAIN_ID=str(domain_id))
    env.setdefault(interface.PUBLICATION_MODE_ENV, 'SYNCHRONOUS')
    return env


def _stats(case, times, lost, baseline=None, targets=(None, None)):
    if not len(times):
        return [_row(f'{case}: no answer', lost, unit='periods')]
    rows = [_row(f'{case}, p50', float(np.median(times)),
                 baseline=None if baseline is None or not len(baseline)
                 else float(np.median(baseline)), target=targets[0]),
            _row(f'{case}, p99', float(np.percentile(times, 99)),
                 baseline=None if baseline is None or not len(baseline)
                 else float(np.percentile(baseline, 99)), target=targets[1])]
    if lost:
        rows.append(_row(f'{case}, unanswered', lost, unit='periods'))
    return rows


def run(quick=False):
    missing = interface.rclpy_missing()
    if missing:
        return [_row('not measured: rclpy cannot be imported here', missing, unit='')]
    seconds = 2.0 if quick else 6.0
    domain_id = dds_config.private_domain_id(DOMAIN_OFFSET)
    env = child_env(domain_id)
    load = os.getloadavg()[0]
    with dds_config.loopback_environment(domain_id), \
            tempfile.TemporaryDirectory(prefix='bench_latency_') as tmp:
        started = time.perf_counter()
        model, walk = build_model()
        build_s = time.perf_counter() - started
        checkpoint = os.path.join(tmp, 'dsm.npz')
        write_checkpoint(checkpoint, model)
        count = 200 if quick else 1000
        rng = np.random.default_rng(1)
        arm = KatanaArm()
        # Where the model has learned (the walk), and off it (0.5 rad about mid posture,
        # mostly far from every prototype: the search's slow case).
        on_walk = walk[rng.integers(0, len(walk), count)]
        off_walk = arm.clamp(arm.mid_posture() + rng.uniform(-0.5, 0.5, (count, 4)))
        compute, compute_cpu = model_cycle_ms(model, on_walk)
        off, _ = model_cycle_ms(model, off_walk)
        children = os.path.join(tmp, 'children.log')
        try:
            with open(children, 'wb') as log:
                raw, raw_lost = measure_raw(env, seconds, log)
                echo = NodeSpec('benchmarks.bench_latency', namespace=NAMESPACE)
                node, node_lost = measure_node(echo, env, seconds, log)
                ctrl, ctrl_lost = measure_node(_controller(checkpoint), env, seconds, log,
                                               reach=True)
                loaded = [] if quick else measure_loaded(checkpoint, env, seconds, log)
        except PeerFailed as err:
            with open(children, errors='replace') as stream:
                tail = stream.read()[-4000:]
            raise PeerFailed(f'{err}; the node processes wrote:\n{tail}') from None
        if not len(ctrl):
            with open(children) as stream:
                raise RuntimeError('the controller never answered:\n' + stream.read())
    neurons = f'DSM {model.n_neurons // 1000}k neurons ({NEURONS_PER_LAYER} per layer)'
    rows = _stats(f'joint_states -> command, {neurons}, 100 Hz', ctrl, ctrl_lost, raw,
                  ('<= 1', '<= 5'))
    rows += _stats('joint_states -> command, echo node on our interface', node, node_lost,
                   raw)
    rows += _stats('raw rclpy JointState round trip, 2 processes, 100 Hz', raw, raw_lost)
    rows += _stats(f'model cycle in process (reach, {neurons}), postures on the walk',
                   compute, 0)
    rows += _stats('the same, CPU time of the thread', compute_cpu, 0)
    rows += _stats('model cycle in process, postures off the walk', off, 0)
    rows += loaded
    rows.append(_row('load average (1 min) at start, cores', f'{load:.2f} / {os.cpu_count()}',
                     unit=''))
    rows.append(_row(f'build {neurons} along a random walk', build_s, unit='s'))
    return rows


def main(args=None):
    """Run the echo node (``python -m katana_sm.ros.launcher benchmarks.bench_latency``)."""
    interface.run(EchoNode, args)


if __name__ == '__main__':
    if '--echo' in sys.argv:
        sys.exit(raw_echo_main(int(sys.argv[sys.argv.index('--echo') + 1])))
    for row in run(quick='--quick' in sys.argv):
        print(row)
