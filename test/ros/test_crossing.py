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

"""Every message type crosses between two processes over DDS, on loopback only."""

import os
import subprocess
import sys
import time

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsParticipant
from cyclonedds.builtin import BuiltinTopicDcpsPublication
from cyclonedds.qos import Policy
from echo_peer import topic_suffix
from katana_sm.ros import backend_dds, interface
import pytest
from ros_support import child_env, HERE
from samples import samples

# Child processes are involved: fail rather than hang if one never answers.
pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope='module')
def peer():
    process = subprocess.Popen([sys.executable, os.path.join(HERE, 'echo_peer.py')],
                               env=child_env(backend='dds'), stderr=subprocess.PIPE, text=True)
    assert 'ready' in process.stderr.readline()
    yield process
    process.terminate()
    process.wait(timeout=30)


@pytest.fixture(scope='module')
def probe():
    interface.select_backend('dds')
    interface.init(['test_crossing'])
    node = interface.Node('wire_probe')
    yield node
    node.destroy_node()
    interface.try_shutdown()


def test_every_message_type_crosses_to_another_process_and_back(peer, probe):
    sent = {name: messages[-1] for name, messages in samples().items()}
    received = {}
    pubs = {}
    for name in sent:
        suffix = topic_suffix(name)
        pubs[name] = probe.create_publisher(name, f'ping/{suffix}')
        probe.create_subscription(name, f'pong/{suffix}',
                                  lambda message, name=name: received.setdefault(name, message))
    deadline = time.monotonic() + 60.0
    while len(received) < len(sent) and time.monotonic() < deadline:
        # Volatile topics: resend until discovery has matched both ways.
        for name, message in sent.items():
            if name not in received:
                pubs[name].publish(message)
        interface.spin_until(probe, lambda: len(received) == len(sent), 0.3)
    assert sorted(received) == sorted(sent)
    for name, message in sent.items():
        assert received[name] == message, name


def remote(reader_topic, predicate, timeout_s=30.0):
    reader = BuiltinDataReader(backend_dds.context().participant, reader_topic)
    deadline = time.monotonic() + timeout_s
    found = []
    while not found and time.monotonic() < deadline:
        found = [s for s in reader.read(N=1000) if predicate(s)]
        time.sleep(0.05)
    return found


def test_the_peer_advertises_loopback_only_and_the_ros_enclave(peer, probe):
    participants = remote(BuiltinTopicDcpsParticipant,
                          lambda s: ('__Pid', str(peer.pid)) in properties(s))
    assert participants, 'peer participant not discovered'
    props = dict(properties(participants[0]))
    # e.g. 'udp/127.0.0.1:39910@1': every locator it offers is on loopback.
    hosts = [a.partition('/')[2].rpartition(':')[0] for a in
             props['__NetworkAddresses'].split(',')]
    assert hosts and all(h.startswith('127.') for h in hosts), props['__NetworkAddresses']
    assert participants[0].qos[Policy.Userdata].data == b'enclave=/;'


def properties(sample):
    return [(p.key, p.value) for p in sample.qos if type(p).__name__ == 'Property']


def test_remote_writers_carry_ros_type_names_and_the_jazzy_type_hash(peer, probe):
    writers = remote(BuiltinTopicDcpsPublication,
                     lambda s: s.topic_name == 'rt/pong/sensor_msgs_JointState')
    assert writers, 'peer writer not discovered'
    writer = writers[0]
    assert writer.type_name == 'sensor_msgs::msg::dds_::JointState_'
    assert writer.qos[Policy.Userdata].data == (
        b'typehash=RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e;')
    assert isinstance(writer.qos[Policy.Reliability], Policy.Reliability.Reliable)
    assert writer.qos[Policy.History].depth == 10
    assert writer.qos[Policy.DataRepresentation].use_cdrv0_representation
    assert not writer.qos[Policy.DataRepresentation].use_xcdrv2_representation
