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
The fixtures of the node tests and the whole graphs (``test/nodes``, ``test/integration``).

They run real node processes over DDS, on loopback, on a domain id of their own.

``ROS_DOMAIN_ID`` is this run's (see :mod:`nodes_support`, offset from ``test/ros``'s),
``KATANA_SM_DDS_RANGE`` is removed and the Fast DDS loopback profile set, so the probe
in this process and every node process (which inherits the environment and gets it
again explicitly) stays on ``lo``.
"""

from katana_sm.ros import dds_config
from katana_sm.ros.launcher import NodeSpec
from nodes_support import node_spec, NodeProcess, Probe, TEST_DOMAIN_ID
import pytest


@pytest.fixture(scope='session', autouse=True)
def loopback_node_domain():
    """Pin ROS_DOMAIN_ID and the loopback configuration for the node tests."""
    with dds_config.loopback_environment(TEST_DOMAIN_ID) as domain:
        yield domain


@pytest.fixture
def start_node(tmp_path):
    """
    Return a function that starts a node process.

    ``start_node(module, **kwargs)`` (keywords of ``node_spec``, and ``unprivileged``
    and ``env`` of :class:`NodeProcess`) returns a :class:`NodeProcess`; every node
    started is stopped (SIGINT, then SIGKILL) when the test ends.
    """
    started = []

    def start(module, unprivileged=False, env=None, **kwargs):
        label = NodeSpec(module).executable
        log = tmp_path / f'{label}-{len(started)}.log'
        node = NodeProcess(node_spec(module, **kwargs), log, unprivileged=unprivileged,
                           env=env)
        started.append(node)
        return node

    yield start
    for node in started:
        node.stop(grace_s=5.0)


@pytest.fixture
def probe(loopback_node_domain):
    """Give the test its own rclpy node, on the node tests' domain."""
    node = Probe()
    yield node
    node.close()
