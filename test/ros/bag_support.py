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
What the bag and analysis tests share (no test here).

DDS traffic stays on loopback, on a domain id of this run's own (offset 50 from
``test/ros``'s 0 and ``test/nodes``'s 67, so that they can share one session). Child
processes get the same environment explicitly.
"""

import csv
import ctypes
import os
import signal
import subprocess
import sys

from katana_sm.ros import dds_config
import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

#: test/, where the publisher's helper (cyclone_peer) is; the source tree above it.
HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROOT = os.path.dirname(HERE)
DOMAIN_OFFSET = 50
TEST_DOMAIN_ID = dds_config.private_domain_id(DOMAIN_OFFSET)
STORE = get_typestore(Stores.ROS2_JAZZY)

#: The demo graph shortened further: ``{steps}`` babbling steps, an evaluation every
#: ``{tool}`` steps of 200 iterations and 8 stops, the tool at ``{tool}``.
SHORT_YAML = """
/reaching_task:
  ros__parameters:
    steps: {steps}
    eval:
      every: {tool}
      iterations: 200
      stops: 8
    tool:
      at_step: {tool}
"""

#: A publisher for the recorder tests, on an independent Cyclone DDS participant (as a
#: lab's robot on rmw_cyclonedds_cpp): numbered std_msgs/String on /bag_test/count in
#: bursts, as fast as it can, from a keep-all writer (which waits for a slow reader
#: rather than drop: what a keep-last writer drops is the publisher's choice, and no
#: recorder gets it back), a PointStamped per burst on /bag_test/point, a String on
#: /bag_test/other
#: and a type no package here defines on /bag_test/unknown, until ``total`` messages
#: or a signal; it prints each CDR payload it sent of the point topic (hex) and the
#: running count.
PUBLISHER = r"""
import sys, time
from cyclone_peer import CyclonePeer, PointStamped, String, Unknown
from cyclonedds.core import DDSException
total, burst = int(sys.argv[1]), int(sys.argv[2])
peer = CyclonePeer()
count = peer.writer('/bag_test/count', String, depth=None)
point = peer.writer('/bag_test/point', PointStamped)
unrecorded = peer.writer('/bag_test/other', String)
unknown = peer.writer('/bag_test/unknown', Unknown)
end = time.monotonic() + 30
while time.monotonic() < end and not (count.get_matched_subscriptions()
                                      and point.get_matched_subscriptions()):
    time.sleep(0.05)
time.sleep(0.5)  # let the recorder's side of the match settle too
sent = 0
while sent < total:
    for _ in range(min(burst, total - sent)):
        while True:
            try:
                count.write(String(data=str(sent)))
                break
            except DDSException:  # blocked past max_blocking_time: the reader lags
                pass
        sent += 1
    msg = PointStamped()
    msg.header.stamp.sec, msg.header.frame_id = sent, 'base_link'
    msg.point.x, msg.point.y, msg.point.z = sent * 0.5, -1.25, 3.0e-3
    point.write(msg)
    unrecorded.write(String(data='not asked for'))
    unknown.write(Unknown(value=1.0))
    print('point', msg.serialize().hex(), flush=True)
    print('sent', sent, flush=True)
    time.sleep(0.02)
print('done', flush=True)
time.sleep(2.0)
"""


def dds_env(**extra):
    """Return a child's environment: this run's domain, loopback, the source tree first."""
    env = dds_config.process_environment(
        {k: v for k, v in os.environ.items() if k != dds_config.RANGE_ENV})
    env.update(PYTHONPATH=os.pathsep.join([ROOT, HERE]), ROS_DOMAIN_ID=str(TEST_DOMAIN_ID),
               PYTHONUNBUFFERED='1')
    env.update({k: str(v) for k, v in extra.items()})
    return env


def loopback_domain():
    """Pin this process to the test domain on loopback (a context manager)."""
    return dds_config.loopback_environment(TEST_DOMAIN_ID)


def _die_with_parent():
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def start(args, log_path):
    """Start ``python args...`` in its own process group, output to ``log_path``."""
    log = open(log_path, 'wb')
    process = subprocess.Popen([sys.executable] + list(args), env=dds_env(), stdout=log,
                               stderr=subprocess.STDOUT, process_group=0,
                               preexec_fn=_die_with_parent)
    process.log_file = log
    return process


def read_log(path):
    with open(path, encoding='utf-8', errors='replace') as stream:
        return stream.read()


def stop(process, signum=signal.SIGINT, timeout_s=20.0):
    """Signal a child's group, wait; SIGKILL it if it will not go; return its exit code."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, signum)
        except ProcessLookupError:
            pass
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=timeout_s)
    process.log_file.close()
    return process.returncode


def read_csv(path):
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


# -- synthetic bags (no DDS) ---------------------------------------------------------------------


def _stamp(ns):
    return STORE.types['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)


def _header(ns):
    return STORE.types['std_msgs/msg/Header'](stamp=_stamp(ns), frame_id='base_link')


def diagnostics(ns, name, values):
    """Return the CDR of a DiagnosticArray with one status of ``values``."""
    types = STORE.types
    status = types['diagnostic_msgs/msg/DiagnosticStatus'](
        level=0, name=name, message='', hardware_id='/test',
        values=[types['diagnostic_msgs/msg/KeyValue'](key=str(k), value=str(v))
                for k, v in values.items()])
    msg = types['diagnostic_msgs/msg/DiagnosticArray'](header=_header(ns), status=[status])
    return STORE.serialize_cdr(msg, 'diagnostic_msgs/msg/DiagnosticArray')


def point(ns, xyz):
    types = STORE.types
    msg = types['geometry_msgs/msg/PointStamped'](
        header=_header(ns), point=types['geometry_msgs/msg/Point'](x=xyz[0], y=xyz[1], z=xyz[2]))
    return STORE.serialize_cdr(msg, 'geometry_msgs/msg/PointStamped')


ARMS = ('/as', '/dsm', '/rl')
MODELS = ('AS', 'DSM', 'RL')


def synthetic_run(evaluations=((0, False), (100, False), (100, True), (200, True)), stops=4,
                  hand_offsets_ns=None):
    """
    Return ``(messages, expected)``: a run's messages in receive order and its rows.

    Each arm ``k`` ends stop ``s`` of evaluation ``e`` at ``target + offset`` with a
    known offset, so the error of every stop is known; neuron counts grow per
    evaluation and are reported before each start.

    :param hand_offsets_ns: as in real time, each arm's hand stamped on its own clock:
        ``offset[k]`` ns after the stop's stamp, a period (10 ms) after a sample 1 m
        away, which a recorder that picks the wrong sample would measure.
    """
    messages = []
    expected = []
    t = 1_000_000_000
    for e, (step, tool) in enumerate(evaluations):
        for k, (arm, model) in enumerate(zip(ARMS, MODELS)):
            t += 1000
            messages.append((arm + '/metrics', t, diagnostics(t, model, {
                'neurons': 10 * e + k, 'phase': 'reach'})))
        t += 1000
        messages.append(('/experiment/events', t, diagnostics(t, 'reaching_task', {
            'event': 'start', 'step': step, 'tool': tool, 'stops': stops,
            'iterations': 10 * stops})))
        errors = {m: [] for m in MODELS}
        for s in range(stops):
            # In real time stops are far apart compared with the hand's period.
            t += 1000 if hand_offsets_ns is None else 100_000_000
            stamp = t
            target = (0.3 + 0.01 * s, -0.1 * e, 0.2)
            for k, (arm, model) in enumerate(zip(ARMS, MODELS)):
                hand = (target[0] + 0.001 * (k + 1) * (s + 1) / (e + 1), target[1], target[2])
                hand_stamp = stamp
                if hand_offsets_ns is not None:
                    hand_stamp += hand_offsets_ns[k]
                    t += 10
                    messages.append((arm + '/hand_position', t, point(
                        hand_stamp - 10_000_000, (hand[0] + 1.0, hand[1], hand[2]))))
                t += 10
                messages.append((arm + '/hand_position', t, point(hand_stamp, hand)))
                errors[model].append(float(np.linalg.norm(np.subtract(hand, target))))
            t += 10
            messages.append(('/experiment/events', t, diagnostics(t, 'reaching_task', {
                'event': 'stop', 'index': s, 'iteration': 10 * s, 'stamp_ns': stamp,
                'x': repr(target[0]), 'y': repr(target[1]), 'z': repr(target[2])})))
        t += 1000
        messages.append(('/experiment/events', t, diagnostics(t, 'reaching_task', {
            'event': 'end', 'step': step, 'tool': tool})))
        for k, model in enumerate(MODELS):
            expected.append({'step': step, 'tool': tool, 'model': model, 'stops': stops,
                             'missing': 0, 'neurons': 10 * e + k, 'errors_m': errors[model]})
    return messages, expected


def write_bag(path, messages, storage='mcap', types=None, hashes=None, version=9,
              compressed=False):
    """
    Write ``(topic, stamp, cdr)`` messages to a bag with plain rosbags.

    :param types: ``{topic: msgtype}`` overrides (default: what the topic's name says).
    :param hashes: ``{topic: (msgdef, rihs01)}`` to store another definition.
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode

    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(path, version=version, storage_plugin=plugin)
    if compressed:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    connections = {}
    for topic, stamp, data in messages:
        if topic not in connections:
            msgtype = (types or {}).get(topic) or (
                'geometry_msgs/msg/PointStamped' if topic.endswith('hand_position')
                else 'diagnostic_msgs/msg/DiagnosticArray')
            if hashes and topic in hashes:
                msgdef, rihs01 = hashes[topic]
                connections[topic] = writer.add_connection(topic, msgtype, msgdef=msgdef,
                                                           rihs01=rihs01)
            else:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=STORE)
        writer.write(connections[topic], stamp, data)
    writer.close()
    return path
