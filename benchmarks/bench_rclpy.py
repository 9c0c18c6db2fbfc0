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
The node graph on rclpy (ROS 2 Jazzy, Fast DDS): start-up, the demo graph, the recorder.

Rows, all measured in this run, on loopback, on domain ids private to it, each beside a
baseline measured in the same run:

- start-up: from starting an ``arm_sim`` process to its first ``joint_states`` here,
  beside a plain rclpy process that publishes one ``JointState`` (interpreter, rclpy
  and discovery: what any node pays);
- the lock-step demo graph (``katana-sm launch demo``), goal <= 60 s, beside the
  lock-step harness running the same protocol in this process;
- the recorder: messages per second it writes of a burst from a plain rclpy publisher
  (keep-last 10, as fast as it can), beside the messages per second the publisher put
  out; and how many of them the bag holds.

The round trips (raw rclpy, our interface, the controller) are in ``bench_latency``.
Where rclpy cannot be imported the module says so in one row and measures nothing.
"""

import os
import subprocess
import sys
import tempfile
import time

from benchmarks.bench_latency import child_env, NAMESPACE, Side, stop_process
from katana_sm.ros import dds_config, interface
from katana_sm.ros.launcher import NodeSpec
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Offset from the other benchmarks' and the tests' domain ids.
DOMAIN_OFFSET = 21
#: A plain rclpy process that publishes JointState until stopped (the start-up baseline).
PLAIN_PUBLISHER = f"""
import time
import rclpy
from katana_sm.ros import dds_config
from sensor_msgs.msg import JointState
dds_config.apply_to_this_process()
rclpy.init()
node = rclpy.create_node('plain_publisher')
pub = node.create_publisher(JointState, '{NAMESPACE}/joint_states', 10)
while rclpy.ok():
    pub.publish(JointState())
    time.sleep(0.01)
"""


def _row(case, value, unit='s', baseline=None, target=None):
    return {'benchmark': 'rclpy', 'case': case, 'value': value, 'unit': unit,
            'baseline': baseline, 'target': target}


def measure_startup(command, env, log, repeat=3):
    """Time from starting ``command`` to its first joint_states here (s), ``repeat`` times."""
    from sensor_msgs.msg import JointState
    times = []
    for _ in range(repeat):
        side = Side(JointState, NAMESPACE + '/joint_states')
        try:
            started = time.perf_counter()
            node = subprocess.Popen(command, env=env, cwd=ROOT, stdout=log,
                                    stderr=subprocess.STDOUT, process_group=0)
            end = started + 60.0
            while not side.answered.is_set() and time.perf_counter() < end:
                side.executor.spin_once(timeout_sec=0.05)
            if side.answered.is_set():
                times.append(time.perf_counter() - started)
            stop_process(node)
        finally:
            side.close()
    return np.array(times)


def measure_demo(env, out_dir, log):
    """Run the lock-step demo graph; return its wall time (s)."""
    from katana_sm import graphs
    from katana_sm.ros.launcher import run_graph
    started = time.perf_counter()
    code = run_graph(graphs.graph('demo', csv_path=os.path.join(out_dir, 'demo.csv')),
                     env=env, timeout_s=900, log=log)
    wall = time.perf_counter() - started
    if code != 0:
        raise RuntimeError(f'the demo graph did not finish (exit code {code})')
    return wall


def measure_harness():
    """Run the lock-step harness on the demo protocol in this process; return its wall (s)."""
    from katana_sm import graphs
    from katana_sm.experiments import katana
    config = katana.make_config(dict(graphs.demo_protocol(), seed=0, workers=1))
    started = time.perf_counter()
    katana.run_seeds(config, 1)
    return time.perf_counter() - started


def measure_recorder(out_dir, count):
    """
    Publish ``count`` Strings as fast as rclpy can while the recorder records them.

    :return: ``(published per s, written per s, messages in the bag)``.
    """
    from katana_sm.ros.bag import BagRecorder
    from katana_sm.ros.bag_read import open_bag
    recorder = BagRecorder(os.path.join(out_dir, 'bench.bag'), ['/bench/burst'],
                           progress_s=0, log=open(os.devnull, 'w'))
    with recorder.running():
        interface.init([])
        node = interface.Node('bench_burst')
        try:
            pub = node.create_publisher('std_msgs/msg/String', '/bench/burst')
            string = node.message_type('std_msgs/msg/String')
            interface.spin_until(node, lambda: pub.get_subscription_count() > 0, 30.0)
            time.sleep(0.5)
            started = time.perf_counter()
            for k in range(count):
                pub.publish(string(data=str(k)))
            published_s = time.perf_counter() - started
            end = time.perf_counter() + 30.0
            while recorder.messages < count and time.perf_counter() < end:
                time.sleep(0.01)
            written_s = time.perf_counter() - started
        finally:
            node.destroy_node()
            interface.try_shutdown()
    with open_bag(os.path.join(out_dir, 'bench.bag')) as opened:
        kept = opened.topics['/bench/burst'].count if '/bench/burst' in opened.topics else 0
    return count / published_s, recorder.messages / written_s, kept


def run(quick=False):
    missing = interface.rclpy_missing()
    if missing:
        return [_row('not measured: rclpy cannot be imported here', missing, unit='')]
    domain_id = dds_config.private_domain_id(DOMAIN_OFFSET)
    load = os.getloadavg()[0]
    rows = []
    with dds_config.loopback_environment(domain_id), \
            tempfile.TemporaryDirectory(prefix='bench_rclpy_') as tmp:
        env = child_env(domain_id)
        with open(os.path.join(tmp, 'children.log'), 'wb') as log:
            arm = NodeSpec('katana_sm.nodes.arm_sim', namespace=NAMESPACE,
                           parameters=(('mode', 'realtime'),))
            repeat = 1 if quick else 3
            ours = measure_startup(arm.command(), env, log, repeat)
            plain = measure_startup([sys.executable, '-c', PLAIN_PUBLISHER], env, log, repeat)
        rows.append(_row('start-up: arm_sim process to first joint_states, median',
                         float(np.median(ours)) if len(ours) else None,
                         baseline=float(np.median(plain)) if len(plain) else None))
        count = 20_000 if quick else 100_000
        published, written, kept = measure_recorder(tmp, count)
        rows.append(_row(f'recorder: {count} Strings from one rclpy publisher, written',
                         written, unit='msg/s', baseline=published))
        rows.append(_row('  of them in the bag', kept, unit='messages', baseline=count))
        if not quick:
            with open(os.path.join(tmp, 'demo.log'), 'w', encoding='utf-8') as log:
                wall = measure_demo(env, tmp, log)
            rows.append(_row('lock-step demo graph (3000 steps, 5 evaluations), wall', wall,
                             baseline=measure_harness(), target='<= 60'))
    rows.append(_row('load average (1 min) at start, cores', f'{load:.2f} / {os.cpu_count()}',
                     unit=''))
    return rows


if __name__ == '__main__':
    for row in run(quick='--quick' in sys.argv):
        print(row)
