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
``katana-sm record`` as a process: bytes as sent, nothing lost when busy, clean stops.

The recorder (``python -m katana_sm.ros.bag``, on rclpy) and a publisher (an independent
Cyclone DDS participant) run as child processes on this run's loopback domain. The
publisher sends numbered messages in bursts as fast as it can, so a bag that holds
``0 .. n-1`` without a gap lost nothing.
"""

import io
import re
import signal
import time

from bag_support import PUBLISHER, read_log, start, stop, STORE
from katana_sm.ros import bag
from katana_sm.ros.bag import record_main
from katana_sm.ros.bag_read import open_bag
import pytest

pytestmark = [pytest.mark.rclpy, pytest.mark.timeout(90)]

COUNT = '/bag_test/count'
POINT = '/bag_test/point'


def recorder(tmp_path, storage, *extra):
    log = tmp_path / 'recorder.log'
    process = start(['-m', 'katana_sm.ros.bag', '-o', str(tmp_path / 'bag'), '--storage',
                     storage, '--progress-s', '0.2', *extra, COUNT, POINT], log)
    return process, log


def publisher(tmp_path, total, burst=2000):
    script = tmp_path / 'publisher.py'
    script.write_text(PUBLISHER)
    log = tmp_path / 'publisher.log'
    return start([str(script), str(total), str(burst)], log), log


def wait_for(predicate, timeout_s, what):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f'timed out waiting for {what}')


def recorded_counts(log):
    return [int(n) for n in re.findall(r'recorded (\d+) messages', read_log(log))]


def numbers(bag_path):
    """Return the numbers on the count topic, in bag order, and the bag's warnings."""
    with open_bag(bag_path) as opened:
        values = [int(STORE.deserialize_cdr(data, 'std_msgs/msg/String').data)
                  for _, _, data in opened.messages([COUNT])]
        return values, list(opened.warnings), opened


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_sigterm_mid_run_leaves_a_bag_that_opens_with_every_message_counted_before_it(
        tmp_path, storage):
    rec, rec_log = recorder(tmp_path, storage)
    pub, pub_log = publisher(tmp_path, total=10**7)
    try:
        wait_for(lambda: any(n >= 20000 for n in recorded_counts(rec_log)), 45,
                 'the recorder to count 20000 messages')
        counted = recorded_counts(rec_log)[-1]
        code = stop(rec, signal.SIGTERM)
    finally:
        stop(pub)
        stop(rec, signal.SIGKILL)
    log = read_log(rec_log)
    assert code == 0, log
    closed = int(re.search(r'closed: (\d+) messages', log).group(1))
    values, warnings, opened = numbers(tmp_path / 'bag')
    assert warnings == []  # opened as a complete bag, not a salvaged one
    # Nothing lost between the first and the last, nothing lost of what was counted.
    assert values == list(range(len(values)))
    assert len(values) + opened.topics[POINT].count == closed >= counted


def test_a_recorder_killed_outright_leaves_a_bag_readable_up_to_its_last_flush(tmp_path):
    rec, rec_log = recorder(tmp_path, 'mcap', '--flush-s', '0.2')
    pub, pub_log = publisher(tmp_path, total=10**7)
    try:
        wait_for(lambda: any(n >= 10000 for n in recorded_counts(rec_log)), 45,
                 'the recorder to count 10000 messages')
        counted = recorded_counts(rec_log)[-1]
        stop(rec, signal.SIGKILL)
    finally:
        stop(pub)
    assert not (tmp_path / 'bag' / 'metadata.yaml').exists()  # it never closed the bag
    values, warnings, opened = numbers(tmp_path / 'bag')
    assert warnings, 'a salvaged bag must say so'
    assert values == list(range(len(values)))
    # What a progress line counted had been flushed to disk before the line was printed.
    assert len(values) + opened.topics[POINT].count >= counted


def test_the_bag_holds_the_bytes_the_cyclone_publisher_sent_and_only_the_topics_asked_for(
        tmp_path):
    rec, rec_log = recorder(tmp_path, 'mcap')
    pub, pub_log = publisher(tmp_path, total=6000, burst=1000)
    try:
        wait_for(lambda: 'done' in read_log(pub_log), 45, 'the publisher to finish')
        wait_for(lambda: any(n >= 6006 for n in recorded_counts(rec_log)), 20,
                 'the recorder to count every message')
        code = stop(rec, signal.SIGINT)
    finally:
        stop(pub)
        stop(rec, signal.SIGKILL)
    assert code == 0, read_log(rec_log)
    # Every message counted, each on its topic.
    assert 'closed: 6006 messages on 2 topics' in read_log(rec_log)
    assert 'no message recorded' not in read_log(rec_log)
    sent = [bytes.fromhex(h) for h in re.findall(r'point ([0-9a-f]+)', read_log(pub_log))]
    with open_bag(tmp_path / 'bag') as opened:
        assert sorted(opened.topics) == [COUNT, POINT]  # not /bag_test/other
        stored = [data for _, _, data in opened.messages([POINT])]
    assert stored == sent and len(sent) == 6
    assert opened.topics[POINT].type_hash == STORE.hash_rihs01('geometry_msgs/msg/PointStamped')
    # The same bytes rosbags' Jazzy serialiser makes of the same message.
    first = STORE.deserialize_cdr(stored[0], 'geometry_msgs/msg/PointStamped')
    assert (first.point.x, first.point.y, first.header.frame_id) == (500.0, -1.25, 'base_link')
    assert bytes(STORE.serialize_cdr(first, 'geometry_msgs/msg/PointStamped')) == stored[0]


def test_record_refuses_an_existing_bag_a_bad_storage_and_a_bad_topic(tmp_path, capsys):
    existing = tmp_path / 'bag'
    existing.mkdir()
    assert record_main(['-o', str(existing)]) == 2
    assert f'{existing}: exists already' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        record_main(['-o', str(tmp_path / 'new'), '--storage', 'rosbag1'])
    assert "invalid choice: 'rosbag1'" in capsys.readouterr().err
    assert record_main(['-o', str(tmp_path / 'new'), '/ok', 'not a topic']) == 2
    assert "'not a topic'" in capsys.readouterr().err
    assert not (tmp_path / 'new').exists()


def test_every_topic_is_recorded_but_those_of_a_type_not_installed_which_are_named(tmp_path):
    log = tmp_path / 'recorder.log'
    rec = start(['-m', 'katana_sm.ros.bag', '-o', str(tmp_path / 'bag'), '--progress-s', '0'],
                log)
    pub, pub_log = publisher(tmp_path, total=200, burst=100)
    try:
        wait_for(lambda: 'done' in read_log(pub_log), 45, 'the publisher to finish')
        wait_for(lambda: 'katana_sm_test_msgs/msg/Unknown' in read_log(log), 20,
                 'the warning about the type not installed')
        time.sleep(1.0)
        code = stop(rec, signal.SIGINT)
    finally:
        stop(pub)
        stop(rec, signal.SIGKILL)
    text = read_log(log)
    assert code == 0, text
    assert ('warning: not recording /bag_test/unknown: its type '
            'katana_sm_test_msgs/msg/Unknown cannot be imported here') in text
    with open_bag(tmp_path / 'bag') as opened:
        assert {COUNT, POINT, '/bag_test/other'} <= set(opened.topics)
        assert '/bag_test/unknown' not in opened.topics
        assert opened.topics[COUNT].count == 200


def test_a_publishers_qos_is_stored_as_jazzy_reports_a_discovered_endpoint():
    from katana_sm.ros.bag import offered_qos
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    from rosbags.rosbag2.metadata import dump_qos_v9

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                     reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     deadline=Duration(seconds=2, nanoseconds=500_000_000),
                     lifespan=Duration(nanoseconds=2**63 - 1),  # as rmw reports infinity
                     liveliness=LivelinessPolicy.MANUAL_BY_TOPIC,
                     liveliness_lease_duration=Duration(seconds=1))
    assert dump_qos_v9([offered_qos(qos)]) == [{
        'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
        'durability': 'transient_local', 'deadline': {'sec': 2, 'nsec': 500000000},
        'lifespan': {'sec': 9223372036, 'nsec': 854775807}, 'liveliness': 'manual_by_topic',
        'liveliness_lease_duration': {'sec': 1, 'nsec': 0},
        'avoid_ros_namespace_conventions': False}]
    # What Fast DDS's discovery does not say of a remote writer: its history.
    unknown = QoSProfile(history=HistoryPolicy.UNKNOWN, depth=0)
    bare = dump_qos_v9([offered_qos(unknown)])[0]
    assert (bare['history'], bare['depth'], bare['reliability'], bare['durability'],
            bare['deadline']) == ('unknown', 0, 'reliable', 'volatile', {'sec': 0, 'nsec': 0})


class FakeWriter:
    """What the recorder calls of rosbags' writer, kept."""

    def __init__(self):
        self.written, self.closed = [], False

    def write(self, connection, stamp, data):
        assert not self.closed
        self.written.append((connection, stamp, data))

    def close(self):
        self.closed = True

    def add_connection(self, topic, msgtype, **kwargs):
        self.connection = dict(kwargs, topic=topic, msgtype=msgtype)
        return topic


def test_a_wake_ups_messages_are_written_in_stamp_order_under_strictly_increasing_stamps(
        tmp_path):
    recorder = bag.BagRecorder(tmp_path / 'bag')
    recorder._writer = FakeWriter()
    topics = [bag._Topic(name, 'std_msgs/msg/String') for name in ('/a', '/b')]
    for topic in topics:
        topic.connection = topic.name
    # (source stamp, arrival, receive stamp, topic, data), as the subscriptions keep them:
    # /b's publisher stamped its message before /a's second, which arrived first; three
    # were received in the same nanosecond.
    recorder._pending = [(10, 0, 500, topics[0], b'a1'), (30, 1, 500, topics[0], b'a2'),
                         (20, 2, 500, topics[1], b'b1'), (40, 3, 400, topics[1], b'b2')]
    recorder._write_pending()
    written = recorder._writer.written
    assert [data for _, _, data in written] == [b'a1', b'b1', b'a2', b'b2']
    stamps = [stamp for _, stamp, _ in written]
    assert stamps == [500, 501, 502, 503]
    assert [t.count for t in topics] == [2, 2] and recorder.messages == 4


def test_what_the_last_drain_takes_is_written_before_the_bag_closes(tmp_path, monkeypatch):
    recorder = bag.BagRecorder(tmp_path / 'bag', log=io.StringIO())
    recorder._writer = FakeWriter()
    topic = bag._Topic('/a', 'std_msgs/msg/String')
    topic.connection = '/a'
    arriving = [[(1, 0, 100, topic, b'late'), (2, 1, 101, topic, b'later')]]

    def take(timeout_s):  # what arrives while the recorder closes, then nothing
        batch = arriving.pop() if arriving else []
        recorder._pending.extend(batch)
        return len(batch)

    monkeypatch.setattr(recorder, '_discover', lambda: None)
    monkeypatch.setattr(recorder, '_take', take)
    monkeypatch.setattr(recorder, '_leave', lambda: None)
    recorder.close()
    assert recorder._writer.closed
    assert [data for _, _, data in recorder._writer.written] == [b'late', b'later']


def test_a_topic_is_recorded_reliable_unless_a_publisher_is_best_effort_latched_if_all_are():
    from rclpy.qos import DurabilityPolicy as D, HistoryPolicy, QoSProfile, ReliabilityPolicy as R

    def offer(reliability, durability):
        return QoSProfile(depth=1, reliability=reliability, durability=durability)

    for offers, expected in (
            ([offer(R.RELIABLE, D.VOLATILE)], (R.RELIABLE, D.VOLATILE)),
            ([offer(R.RELIABLE, D.TRANSIENT_LOCAL)] * 2, (R.RELIABLE, D.TRANSIENT_LOCAL)),
            ([offer(R.RELIABLE, D.TRANSIENT_LOCAL), offer(R.BEST_EFFORT, D.VOLATILE)],
             (R.BEST_EFFORT, D.VOLATILE)),
            ([], (R.RELIABLE, D.VOLATILE))):
        qos = bag.recording_qos(offers)
        assert (qos.reliability, qos.durability) == expected, offers
        assert qos.history == HistoryPolicy.KEEP_ALL


def test_a_relative_topic_is_recorded_under_its_absolute_name_and_hidden_ones_only_if_asked(
        tmp_path):
    assert bag.normalize_topic('bag_test/count') == '/bag_test/count'
    assert bag.normalize_topic('/bag_test/count') == '/bag_test/count'
    every = bag.BagRecorder(tmp_path / 'every')
    assert every._selected('/bag_test/count') and not every._selected('/_hidden/count')
    asked = bag.BagRecorder(tmp_path / 'asked', ['_hidden/count'])
    assert asked._selected('/_hidden/count') and not asked._selected('/bag_test/count')


def test_a_topic_is_stored_under_the_type_hash_its_publisher_announces_with_a_warning(tmp_path):
    from rclpy.qos import QoSProfile

    class Info:
        qos_profile = QoSProfile(depth=1)
        topic_type_hash = 'RIHS01_' + 'ab' * 32  # not Jazzy's std_msgs/String

    class Node:
        def get_publishers_info_by_topic(self, name):
            return [Info()]

    recorder = bag.BagRecorder(tmp_path / 'bag', log=io.StringIO())
    recorder._node, recorder._store, recorder._writer = Node(), STORE, FakeWriter()
    recorder._connect(bag._Topic('/a', 'std_msgs/msg/String'))
    assert recorder._writer.connection['rihs01'] == Info.topic_type_hash
    jazzy = STORE.hash_rihs01('std_msgs/msg/String')
    assert recorder.warnings == [f'/a: its publisher announces type hash {Info.topic_type_hash} '
                                 f"for std_msgs/msg/String, Jazzy's is {jazzy}; recorded under "
                                 "the publisher's"]


def test_a_topic_seen_only_through_its_subscribers_is_recorded_once_a_publisher_shows(
        tmp_path):
    # Subscribed to before any publisher was known, the reader was volatile, and a
    # transient-local publisher's history was lost: a demo graph's second bag lacked
    # the first 85 of COMBINED's hand samples, which the live recorder had.
    from rclpy.qos import DurabilityPolicy, QoSProfile

    class Info:
        qos_profile = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        topic_type_hash = 'INVALID'

    class Node:
        publishers, made = [], []

        def get_topic_names_and_types(self):
            return [('/a', ['std_msgs/msg/String'])]

        def get_publishers_info_by_topic(self, name):
            return list(self.publishers)

        def create_subscription(self, msg_type, name, callback, qos, raw, **kwargs):
            self.made.append((name, qos))
            return object()

    recorder = bag.BagRecorder(tmp_path / 'bag', log=io.StringIO())
    recorder._node = Node()
    recorder._discover()
    assert recorder.topics == {} and Node.made == []
    Node.publishers = [Info()]
    recorder._discover()
    (name, qos), = Node.made
    assert name == '/a' and qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def test_a_progress_line_is_printed_once_what_it_counts_is_flushed(tmp_path, monkeypatch):
    events = []
    recorder = bag.BagRecorder(tmp_path / 'bag', log=io.StringIO(), progress_s=0.01,
                               flush_s=100.0)
    recorder._writer = FakeWriter()
    recorder._next_discovery = recorder._next_flush = time.monotonic() + 100.0
    recorder._next_progress = time.monotonic()
    monkeypatch.setattr(recorder, '_take', lambda timeout_s: 0)
    monkeypatch.setattr(bag, '_flush', lambda writer: events.append('flush'))
    monkeypatch.setattr(recorder, '_say', lambda text: events.append(text.split()[0]))
    recorder.spin_once(timeout_s=0.0)
    assert events == ['flush', 'recorded']
