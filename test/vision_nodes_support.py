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
Node processes and an in-process probe for the pybullet and tracker node tests.

The pattern of ``test/ros/conftest.py``: every process runs the DDS backend on
loopback (``CYCLONEDDS_URI`` is the loopback XML, ``KATANA_SM_DDS_RANGE``
removed) on a private ``ROS_DOMAIN_ID`` derived from the pid, offset from
``test/ros``'s and ``test/nodes``' so the three can share one pytest session.
"""

import contextlib
import ctypes
import os
import re
import signal
import subprocess
import time

from katana_sm.ros import dds_config
from katana_sm.ros.launcher import NodeSpec

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
#: test/ros uses offset 0 and test/nodes 67 on ``100 + (pid + offset) % 133``.
DOMAIN_OFFSET = 33
TEST_DOMAIN_ID = dds_config.private_domain_id(DOMAIN_OFFSET)
JOINTS = ('katana_motor1_pan_joint', 'katana_motor2_lift_joint',
          'katana_motor3_lift_joint', 'katana_motor4_lift_joint')


@contextlib.contextmanager
def loopback_domain():
    """Pin this process to the loopback configuration and the private domain."""
    with dds_config.loopback_environment(TEST_DOMAIN_ID) as domain:
        yield domain


def node_env():
    env = dict(os.environ)
    env.pop(dds_config.RANGE_ENV, None)
    env.update(PYTHONPATH=ROOT, KATANA_SM_BACKEND='dds', ROS_DOMAIN_ID=str(TEST_DOMAIN_ID),
               CYCLONEDDS_URI=dds_config.LOCALHOST_XML, PYTHONUNBUFFERED='1')
    return env


def _die_with_parent():
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


class NodeProcess:
    """One node as a child process in its own group, its output in a log file."""

    def __init__(self, module, log_path, namespace=None, parameters=None, remaps=()):
        self.spec = NodeSpec(module, namespace=namespace,
                             parameters=tuple((parameters or {}).items()),
                             remaps=tuple(remaps))
        self.log_path = str(log_path)
        self._log = open(self.log_path, 'wb')
        self.process = subprocess.Popen(self.spec.command(), env=node_env(), stdout=self._log,
                                        stderr=subprocess.STDOUT, process_group=0,
                                        preexec_fn=_die_with_parent)

    def alive(self):
        return self.process.poll() is None

    def log(self):
        with open(self.log_path, encoding='utf-8', errors='replace') as stream:
            return stream.read()

    def wait_log(self, pattern, timeout_s=20.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and self.alive():
            if re.search(pattern, self.log()):
                return True
            time.sleep(0.05)
        return bool(re.search(pattern, self.log()))

    def stop(self, grace_s=5.0):
        """SIGINT to the group, SIGKILL after ``grace_s``."""
        if self.alive():
            os.killpg(self.process.pid, signal.SIGINT)
            try:
                self.process.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=grace_s)
        self._log.close()
        return self.process.returncode


class Probe:
    """The test's own DDS node."""

    def __init__(self, name='vision_probe'):
        from katana_sm.ros import interface
        self.interface = interface
        interface.select_backend('dds')
        interface.init([name])
        self.node = interface.Node(name)
        self.received = {}

    def close(self):
        self.node.destroy_node()
        self.interface.try_shutdown()

    def message(self, type_name, **fields):
        return self.node.message_type(type_name)(**fields)

    def publisher(self, type_name, topic):
        return self.node.create_publisher(type_name, topic)

    def listen(self, type_name, topic, depth=200):
        """Subscribe to ``topic``; return the list receiving its messages."""
        messages = self.received.setdefault(topic, [])
        self.node.create_subscription(type_name, topic, messages.append, depth=depth)
        return messages

    def spin_until(self, predicate, timeout_s):
        return self.interface.spin_until(self.node, predicate, timeout_s)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.interface.spin_once(self.node, min(0.02, max(0.0, end - time.monotonic())))

    def wait_matched(self, publisher, count=1, timeout_s=30.0):
        writer = publisher._writer
        return self.spin_until(lambda: len(writer.get_matched_subscriptions()) >= count,
                               timeout_s)


# -- messages ----------------------------------------------------------------------------


def set_stamp(header, ns):
    header.stamp.sec, header.stamp.nanosec = int(ns // 1_000_000_000), int(ns % 1_000_000_000)


def stamp_ns(header):
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def xyz(msg):
    return (msg.point.x, msg.point.y, msg.point.z)


def float_array(probe, values):
    return probe.message('std_msgs/msg/Float64MultiArray', data=[float(v) for v in values])


def point(probe, position, ns, frame_id='base_link'):
    msg = probe.message('geometry_msgs/msg/PointStamped')
    set_stamp(msg.header, ns)
    msg.header.frame_id = frame_id
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in position)
    return msg


def statuses(msg):
    """Return ``{status name: {key: value}}`` of a DiagnosticArray."""
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}
