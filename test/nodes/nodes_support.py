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
What the node tests share: node processes on a private domain, and an in-process probe.

The processes and the probe are :mod:`node_harness`'s, on this run's own
``ROS_DOMAIN_ID``, which is offset from ``test/ros``'s so both directories can run
in one pytest session.
"""

import math
import time

from katana_sm.ros import dds_config
from katana_sm.ros.launcher import NodeSpec
import node_harness

#: test/ros uses ``100 + pid % 133``; this offset keeps the two apart in one session.
DOMAIN_OFFSET = 67
TEST_DOMAIN_ID = dds_config.private_domain_id(DOMAIN_OFFSET)

JOINTS = ('katana_motor1_pan_joint', 'katana_motor2_lift_joint',
          'katana_motor3_lift_joint', 'katana_motor4_lift_joint')


def node_env(**extra):
    """Return the environment of a node process of these tests."""
    return node_harness.node_env(TEST_DOMAIN_ID, **extra)


def node_spec(module, namespace=None, params_files=(), parameters=None, remaps=()):
    """Return the :class:`NodeSpec` of ``module`` with ``parameters`` as a dict."""
    return NodeSpec(module, namespace=namespace, params_files=tuple(params_files),
                    parameters=tuple((parameters or {}).items()), remaps=tuple(remaps))


class NodeProcess(node_harness.NodeProcess):
    """One node as a child process on these tests' domain (see :mod:`node_harness`)."""

    def __init__(self, spec, log_path, **kwargs):
        super().__init__(spec, log_path, TEST_DOMAIN_ID, **kwargs)


Probe = node_harness.Probe
float_array = node_harness.float_array
diagnostics = node_harness.diagnostics


# -- messages ----------------------------------------------------------------------------


def set_stamp(header, seconds):
    ns = int(round(seconds * 1e9))
    header.stamp.sec, header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000


def stamp_s(header):
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def joint_state(probe, positions, names=JOINTS, stamp=None):
    msg = probe.message('sensor_msgs/msg/JointState', name=list(names),
                        position=[float(v) for v in positions], velocity=[], effort=[])
    set_stamp(msg.header, time.time() if stamp is None else stamp)
    return msg


def point(probe, xyz, stamp=None):
    msg = probe.message('geometry_msgs/msg/PointStamped')
    set_stamp(msg.header, time.time() if stamp is None else stamp)
    msg.header.frame_id = 'base_link'
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


def play_arm(probe, states, metrics, phases):
    """
    Play one arm and its controller for the reaching task: a joint state, the phase.

    The phase reported on ``metrics`` is the last one the task published on ``phases``
    (a :meth:`Probe.listen` list), ``babble`` before any.
    """
    phase = str(phases[-1][1].data) if phases else 'babble'
    states.publish(joint_state(probe, [0.0, 1.0, 0.0, 0.0]))
    status = probe.message('diagnostic_msgs/msg/DiagnosticStatus', name='DSM', values=[
        probe.message('diagnostic_msgs/msg/KeyValue', key='phase', value=phase)])
    metrics.publish(probe.message('diagnostic_msgs/msg/DiagnosticArray', status=[status]))


def finite(values):
    return all(math.isfinite(v) for v in values)
