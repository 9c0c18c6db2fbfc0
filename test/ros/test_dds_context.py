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

"""The DDS backend's context: try_shutdown deletes what it made, at once."""

from katana_sm.ros import backend_dds, interface


def test_try_shutdown_releases_the_domain_for_a_new_context_in_this_process():
    # A new context on the same domain id needs the last one's participant and domain
    # deleted, not left to the garbage collector (a traceback may keep them alive).
    kept = []
    for round_ in range(3):
        interface.select_backend('dds')
        interface.init([f'reinit{round_}'])
        node = interface.Node(f'reinit{round_}')
        node.create_publisher('std_msgs/msg/String', 'reinit')
        kept.append(backend_dds.context())
        node.destroy_node()
        interface.try_shutdown()
        interface.try_shutdown()  # twice is harmless
        assert not backend_dds.ok()
    assert all(context.topics == {} for context in kept)


def _discovery_reader():
    """A raw participant reading ``ros_discovery_info`` as rmw_cyclonedds does."""
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from katana_sm.ros import dds_config
    from katana_sm.ros.msg.rmw_dds_common import ParticipantEntitiesInfo
    participant = DomainParticipant(dds_config.domain_id())
    topic = Topic(participant, backend_dds.DISCOVERY_TOPIC, ParticipantEntitiesInfo)
    return participant, DataReader(participant, topic, qos=backend_dds.discovery_qos())


def test_nodes_are_announced_on_ros_discovery_info_with_their_endpoints():
    import time
    interface.select_backend('dds')
    interface.init(['announce'])
    try:
        node = interface.Node('announcer')
        node.create_publisher('std_msgs/msg/String', 'chatter')
        node.create_subscription('std_msgs/msg/String', 'other', lambda msg: None)
        context = backend_dds.context()
        (impl,) = context.nodes
        # A late joiner still gets the last state (transient local, depth 1).
        participant, reader = _discovery_reader()
        ours, end = [], time.monotonic() + 10.0
        while not ours and time.monotonic() < end:
            ours = [s for s in reader.take(N=20) if bytes(s.gid.data) == context.gid]
            time.sleep(0.05)
        assert ours, 'no ParticipantEntitiesInfo from our participant'
        (info,) = ours[-1].node_entities_info_seq
        assert (info.node_namespace, info.node_name) == ('/', 'announcer')
        # GIDs are the DDS GUIDs of the participant and of each endpoint.
        assert context.gid == context.participant.guid.bytes and len(context.gid) == 16
        writers = [p._writer.guid.bytes for p in impl.publishers]
        readers = [s._reader.guid.bytes for s in impl.subscriptions]
        assert len(writers) == 1 and len(readers) == 1 and writers != readers
        assert [bytes(g.data) for g in info.writer_gid_seq] == writers
        assert [bytes(g.data) for g in info.reader_gid_seq] == readers
        # A node that goes away is withdrawn.
        node.destroy_node()
        end = time.monotonic() + 10.0
        left = None
        while left is None and time.monotonic() < end:
            for sample in reader.take(N=20):
                if bytes(sample.gid.data) == context.gid:
                    left = sample
            time.sleep(0.05)
        assert left is not None and left.node_entities_info_seq == []
        participant.__del__()
    finally:
        interface.try_shutdown()
