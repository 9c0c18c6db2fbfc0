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
Raw Cyclone DDS round trip on loopback, and Image serialisation speed.

Rows: the round trip of a 6-joint ``sensor_msgs/JointState`` between this process and
an echo process (raw DataWriter/DataReader/WaitSet, our types and QoS, the loopback
configuration, a domain id private to this run), p50 and p99 in microseconds; and the
time to serialise and deserialise a 640x480 rgb8 ``sensor_msgs/Image`` with our
one-copy ``bytes`` path, beside the plain ``sequence[uint8]`` that cyclonedds gives
by default (same fields, same bytes on the wire).
"""

import dataclasses
import os
import subprocess
import sys
import time

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import sequence, uint32, uint8
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from katana_sm.ros import dds_config
from katana_sm.ros.backend_dds import endpoint_qos
from katana_sm.ros.msg.sensor_msgs import Image, JointState
from katana_sm.ros.msg.std_msgs import Header
from katana_sm.ros.realtime import set_thread_priority
import numpy as np

JOINTS = ['katana_motor1_pan_joint', 'katana_motor2_lift_joint', 'katana_motor3_lift_joint',
          'katana_motor4_lift_joint', 'katana_motor5_wrist_roll_joint', 'katana_r_finger_joint']


@dataclasses.dataclass
@final
class PlainImage(IdlStruct, typename='sensor_msgs::msg::dds_::Image_'):
    """sensor_msgs/Image as cyclonedds serialises it by default (one int per byte)."""

    header: Header = dataclasses.field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ''
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = dataclasses.field(default_factory=list)


def _row(case, value, unit, baseline=None, target=None):
    return {'benchmark': 'dds', 'case': case, 'value': value, 'unit': unit,
            'baseline': baseline, 'target': target}


def _endpoints(topic_out, topic_in):
    domain_id = dds_config.domain_id()
    domain = Domain(domain_id, dds_config.config_xml())
    participant = DomainParticipant(domain_id)
    qos = endpoint_qos(JointState, 10, True)
    writer = DataWriter(participant, Topic(participant, topic_out, JointState), qos=qos)
    reader = DataReader(participant, Topic(participant, topic_in, JointState), qos=qos)
    waitset = WaitSet(participant)
    waitset.attach(ReadCondition(reader, SampleState.NotRead | ViewState.Any | InstanceState.Any))
    return domain, participant, writer, reader, waitset


def echo_main(priority=0):
    """
    Child process: send back every JointState from ``rt/bench/ping`` on ``rt/bench/pong``.

    :param priority: SCHED_FIFO priority of the process once its endpoints exist (0: none).
    """
    entities = _endpoints('rt/bench/pong', 'rt/bench/ping')  # keep the participant alive
    _, _, writer, reader, waitset = entities
    if priority:
        set_thread_priority(priority)
    while True:
        waitset.wait(duration(seconds=1))
        for sample in reader.take(N=10):
            if sample.header.frame_id == 'stop':
                return 0
            writer.write(sample)


def stop_echo(echo, timeout_s=5.0):
    """Wait for the echo process, told to stop, to end; kill it if it does not."""
    try:
        echo.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        echo.kill()
        echo.wait()


def round_trip_us(count):
    """Return round-trip times (us) of ``count`` JointStates to an echo process and back."""
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env['PYTHONPATH'] = os.pathsep.join(p for p in (root, env.get('PYTHONPATH')) if p)
    echo = subprocess.Popen([sys.executable, '-m', 'benchmarks.bench_dds', '--echo'], env=env)
    try:
        entities = _endpoints('rt/bench/ping', 'rt/bench/pong')  # keep the participant alive
        _, _, writer, reader, waitset = entities
        message = JointState(name=JOINTS, position=[0.1] * 6, velocity=[0.0] * 6, effort=[])
        deadline = time.monotonic() + 30.0
        while not reader.take(N=10):  # discovery: until the first echo comes back
            if time.monotonic() > deadline or echo.poll() is not None:
                raise RuntimeError('the echo process did not answer')
            writer.write(message)
            waitset.wait(duration(milliseconds=50))
        times = []
        for _ in range(count + 50):
            start = time.perf_counter_ns()
            writer.write(message)
            got = []
            while not got:
                waitset.wait(duration(seconds=1))
                got = reader.take(N=10)
            times.append((time.perf_counter_ns() - start) / 1000.0)
        writer.write(JointState(header=Header(frame_id='stop')))
        return np.array(times[50:])
    finally:
        stop_echo(echo)


def _median_ms(function, repeat):
    function()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e3


def image_rows(repeat):
    pixels = np.random.default_rng(0).integers(0, 256, 480 * 640 * 3, dtype=np.uint8)
    fields = {'height': 480, 'width': 640, 'encoding': 'rgb8', 'step': 1920}
    fast = Image(data=pixels.tobytes(), **fields)
    plain = PlainImage(data=pixels.tolist(), **fields)
    fast_bytes, plain_bytes = fast.serialize(), plain.serialize()
    assert fast_bytes == plain_bytes, 'the two paths must put the same bytes on the wire'
    return [
        _row('Image 640x480 rgb8 serialise', _median_ms(fast.serialize, repeat), 'ms',
             baseline=_median_ms(plain.serialize, max(3, repeat // 10)), target='<= 1'),
        _row('Image 640x480 rgb8 deserialise',
             _median_ms(lambda: Image.deserialize(fast_bytes), repeat), 'ms',
             baseline=_median_ms(lambda: PlainImage.deserialize(plain_bytes),
                                 max(3, repeat // 10)), target='<= 1'),
    ]


def run(quick=False):
    # A domain of its own, and the loopback configuration whatever the caller set.
    with dds_config.loopback_environment(dds_config.private_domain_id()):
        times = round_trip_us(300 if quick else 3000)
    rows = [_row('JointState (6 joints) round trip, 2 processes, p50', float(np.median(times)),
                 'us'),
            _row('JointState (6 joints) round trip, 2 processes, p99',
                 float(np.percentile(times, 99)), 'us')]
    return rows + image_rows(10 if quick else 50)


if __name__ == '__main__':
    if '--echo' in sys.argv:
        args = sys.argv[sys.argv.index('--echo') + 1:]
        sys.exit(echo_main(int(args[0]) if args else 0))
    for row in run(quick='--quick' in sys.argv):
        print(row)
