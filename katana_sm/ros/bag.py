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
Record topics from Cyclone DDS into a rosbag2 bag: ``ros2 bag record`` without ROS 2.

:class:`BagRecorder` joins the DDS domain (loopback unless opted out, see
:mod:`katana_sm.ros.dds_config`), discovers the publishers of the ROS topics
(``rt/<name>``) it is asked for (all by default) and subscribes to each topic with
the type katana_sm knows for it. What it writes, with ``rosbags``, is what Jazzy's
recorder writes:

- the CDR bytes of every sample exactly as received (never deserialised);
- per topic, the QoS profile each publisher offered, in metadata version 9's form
  (``history: keep_last``, ``reliability: reliable``, durations as ``sec``/``nsec``,
  infinity as 9223372036 s 854775807 ns), and the type's ``RIHS01`` hash as the
  publisher announced it in its USER_DATA (``typehash=...;``, as rmw_cyclonedds
  does), in ``metadata.yaml`` and, for MCAP, in each channel's ``topic_type_hash``;
- the receive time as each message's timestamp.

Its readers keep all history (``KEEP_ALL``, reliable when the publishers are), so
a busy recorder delays acknowledgements instead of losing samples; the samples of
one wake-up are written in the order they were published (their source stamps).
Completed data reaches the disk every ``flush_s`` (an MCAP chunk, an SQLite
commit), so even a recorder killed with SIGKILL leaves a bag
:func:`katana_sm.ros.bag_read.open_bag` can mostly read. SIGINT and SIGTERM stop it
cleanly: it takes every sample already received, writes it and closes the bag.

Command line (what ``katana-sm record`` runs)::

    python -m katana_sm.ros.bag -o BAG [--storage mcap|sqlite3] [TOPIC ...]
"""

import argparse
import io
import os
import signal
import sys
import threading
import time

from katana_sm.ros import dds_config, names
from katana_sm.ros.bag_read import BagError

#: Storage plugins, the first is the default (as on Jazzy).
STORAGES = ('mcap', 'sqlite3')
#: The rosbag2 metadata version Jazzy writes.
BAG_VERSION = 9
_NS = 1_000_000_000
#: DDS_INFINITY; split into sec/nsec it is RMW_DURATION_INFINITE (9223372036 s 854775807 ns).
_DDS_INFINITY = 2**63 - 1


def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)


# -- what Jazzy writes about a publisher ----------------------------------------------------------


def _duration(ns):
    from rosbags.interfaces import QosTime
    ns = _DDS_INFINITY if ns is None or ns >= _DDS_INFINITY else int(ns)
    return QosTime(ns // _NS, ns % _NS)


#: The vendor id that Cyclone DDS puts first in every GUID (RTPS 9.3.1.5).
CYCLONE_VENDOR_ID = b'\x01\x10'


def offered_qos(dds_qos, guid=None):
    """
    Return a publisher's DDS QoS as the profile rosbag2 stores (``rosbags.interfaces.Qos``).

    As rmw_cyclonedds reports a discovered endpoint: a history the discovery data does
    not carry is ``unknown`` with depth 0, durability other than volatile or
    transient-local is ``unknown``, missing durations are infinite. The history is not
    in the standard discovery data: Cyclone DDS announces it in an extension of its
    own, Fast DDS (rclpy's rmw_fastrtps) does not, and Cyclone's reader then shows its
    default (keep last 1); so a writer whose GUID is not Cyclone's has an ``unknown``
    history, as rmw_fastrtps reports one.

    :param guid: the writer's GUID (16 bytes), None if it is not known.
    """
    from cyclonedds.qos import Policy
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability)

    history, depth = QosHistory.UNKNOWN, 0
    policy = dds_qos[Policy.History]
    if guid is not None and bytes(guid)[:2] != CYCLONE_VENDOR_ID:
        policy = None
    if policy == Policy.History.KeepAll:
        history = QosHistory.KEEP_ALL
    elif isinstance(policy, Policy.History.KeepLast):
        history, depth = QosHistory.KEEP_LAST, int(policy.depth)
    policy = dds_qos[Policy.Reliability]
    reliability = (QosReliability.BEST_EFFORT if policy == Policy.Reliability.BestEffort
                   else QosReliability.RELIABLE)
    policy = dds_qos[Policy.Durability]
    durability = {Policy.Durability.Volatile: QosDurability.VOLATILE,
                  Policy.Durability.TransientLocal: QosDurability.TRANSIENT_LOCAL,
                  None: QosDurability.VOLATILE}.get(policy, QosDurability.UNKNOWN)
    policy = dds_qos[Policy.Liveliness]
    if policy is None or isinstance(policy, Policy.Liveliness.Automatic):
        liveliness = QosLiveliness.AUTOMATIC
    elif isinstance(policy, Policy.Liveliness.ManualByTopic):
        liveliness = QosLiveliness.MANUAL_BY_TOPIC
    else:
        liveliness = QosLiveliness.UNKNOWN
    deadline = dds_qos[Policy.Deadline]
    lifespan = dds_qos[Policy.Lifespan]
    return Qos(history, depth, reliability, durability,
               _duration(deadline.deadline if deadline is not None else None),
               _duration(lifespan.lifespan if lifespan is not None else None),
               liveliness, _duration(getattr(policy, 'lease_duration', None)), False)


def announced_type_hash(dds_qos):
    """Return the ``RIHS01_...`` hash in an endpoint's USER_DATA (``typehash=...;``), or ''."""
    from cyclonedds.qos import Policy

    policy = dds_qos[Policy.Userdata]
    if policy is None:
        return ''
    text = bytes(policy.data).decode('ascii', errors='replace')
    for item in text.split(';'):
        key, _, value = item.partition('=')
        if key.strip() == 'typehash':
            return value.strip()
    return ''


# -- the writer: rosbags, plus the MCAP channel key Jazzy adds ----------------------------------


def _writer_class():
    """Return a rosbags ``Writer`` whose MCAP channels also carry ``topic_type_hash``."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    try:
        from rosbags.rosbag2 import storage_mcap as mcap
        base, write_string, write_channel = mcap.McapWriter, mcap.write_string, mcap.write_channel
        channel_type = mcap.Channel
    except (ImportError, AttributeError):
        return Writer

    class JazzyMcapWriter(base):
        """rosbags' MCAP writer with Jazzy's channel metadata (QoS and type hash)."""

        def add_connection(self, connection, offered_qos_profiles):
            metadata = io.BytesIO()
            write_string(metadata, 'offered_qos_profiles')
            write_string(metadata, offered_qos_profiles)
            write_string(metadata, 'topic_type_hash')
            write_string(metadata, connection.digest)
            self.channels.append(channel_type(connection.id, connection.msgtype,
                                              connection.topic,
                                              connection.ext.serialization_format,
                                              metadata.getvalue()))
            self.channel_stats[connection.id] = 0
            write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    class JazzyWriter(Writer):
        STORAGE_PLUGINS = dict(Writer.STORAGE_PLUGINS)
        STORAGE_PLUGINS[StoragePlugin.MCAP] = JazzyMcapWriter

    return JazzyWriter


def _flush(writer):
    """Put what the writer holds on disk (close the MCAP chunk, commit SQLite)."""
    storage = writer.storage
    if storage is None:
        return
    chunk = getattr(storage, 'chunk', None)
    if chunk is not None and hasattr(storage, 'close_chunk'):
        if chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()
    elif hasattr(storage, 'conn'):
        storage.conn.commit()


# -- the recorder ------------------------------------------------------------------------------


class _Topic:
    """One recorded topic: its reader, its bag connection (made at the first sample)."""

    def __init__(self, name, msg_class, reader, condition):
        self.name = name
        self.msg_class = msg_class
        self.reader = reader
        self.condition = condition
        self.connection = None
        self.count = 0


def normalize_topic(name):
    """Return the absolute form of a topic given on the command line (``a/b`` -> ``/a/b``)."""
    return names.expand_topic_name(name, '/', 'recorder')


class BagRecorder:
    """
    Record ROS topics from DDS into a new rosbag2 bag.

    :param output: the bag directory to create (it must not exist).
    :param topics: topic names to record; empty: every topic that appears.
    :param storage: ``'mcap'`` (default) or ``'sqlite3'``.
    :param domain_id: DDS domain (default ``ROS_DOMAIN_ID``).
    :param config_xml: Cyclone configuration (default :func:`dds_config.config_xml`,
        loopback unless ``KATANA_SM_DDS_RANGE=subnet``).
    :param log: where progress and warnings go (default stderr).
    :param progress_s: period of the ``recorded N messages`` lines (0: none).
    :param flush_s: how often completed data is put on disk.
    :raises BagError: for a bad storage name or an existing ``output``.

    Use :meth:`run` (until :meth:`request_stop`, SIGINT or SIGTERM) or, around other
    work, ``with recorder.running(): ...`` (a background thread).
    """

    def __init__(self, output, topics=(), storage='mcap', domain_id=None, config_xml=None,
                 log=None, progress_s=1.0, flush_s=1.0):
        if storage not in STORAGES:
            raise BagError(f'storage {storage!r}: expected one of {", ".join(STORAGES)}')
        self.output = os.fspath(output)
        if os.path.exists(self.output):
            raise BagError(f'{self.output}: exists already; a bag is never overwritten')
        self.requested = [normalize_topic(t) for t in topics]
        self.storage = storage
        self.domain_id = dds_config.domain_id() if domain_id is None else int(domain_id)
        self.config_xml = dds_config.config_xml() if config_xml is None else config_xml
        self.log = log or sys.stderr
        self.progress_s = float(progress_s)
        self.flush_s = float(flush_s)
        if not self.progress_s >= 0 or not self.flush_s > 0:
            raise BagError(f'progress_s must be >= 0 and flush_s > 0, got {progress_s!r} and '
                           f'{flush_s!r}')
        self.topics = {}
        self.messages = 0
        self.warnings = []
        self._warned = set()
        self._stop = threading.Event()
        self._thread = None
        self._writer = None
        self._closed = False
        self._last_stamp = 0

    # -- life cycle ----------------------------------------------------------------------------

    def start(self):
        """Join the domain and create the bag; safe to call twice."""
        if self._writer is not None:
            return self
        try:
            from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
            from cyclonedds.core import DDSException, GuardCondition, ReadCondition
            from cyclonedds.core import InstanceState, SampleState, ViewState, WaitSet
            from cyclonedds.domain import Domain, DomainParticipant
            from cyclonedds.qos import Policy, Qos
            from rosbags.rosbag2 import StoragePlugin
        except ImportError as err:
            raise BagError(f'recording needs cyclonedds and rosbags ({err}); '
                           "pip install 'katana_sm[dds]'") from None

        self._domain = None
        if self.config_xml:
            try:
                # Created first, our XML (not CYCLONEDDS_URI) configures the domain.
                self._domain = Domain(self.domain_id, self.config_xml)
            except DDSException:
                pass  # this process has the domain already (configured the same way)
        self._participant = DomainParticipant(self.domain_id,
                                              qos=Qos(Policy.Userdata(b'enclave=/;')))
        self._waitset = WaitSet(self._participant)
        self._guard = GuardCondition(self._participant)
        self._waitset.attach(self._guard)
        self._mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._read_condition = ReadCondition
        self._publications = BuiltinDataReader(self._participant, BuiltinTopicDcpsPublication)
        self._publications_condition = ReadCondition(self._publications, self._mask)
        self._waitset.attach(self._publications_condition)
        self._publishers = {}
        self._store = _typestore()
        plugin = StoragePlugin.MCAP if self.storage == 'mcap' else StoragePlugin.SQLITE3
        try:
            writer = _writer_class()(self.output, version=BAG_VERSION, storage_plugin=plugin)
            writer.open()
        except Exception as err:
            raise BagError(f'{self.output}: cannot create the bag: {err}') from None
        self._writer = writer
        self._started = time.monotonic()
        self._next_progress = self._started + self.progress_s
        self._next_flush = self._started + self.flush_s
        return self

    def request_stop(self):
        """Make :meth:`run` finish: safe from signal handlers and other threads."""
        self._stop.set()
        guard = getattr(self, '_guard', None)
        if guard is not None:
            guard.set(True)

    def run(self, handle_signals=True):
        """
        Record until :meth:`request_stop` (or SIGINT/SIGTERM), then close the bag.

        :param handle_signals: install SIGINT/SIGTERM handlers (main thread only).
        :return: :meth:`stats`.
        """
        self.start()
        previous = {}
        if handle_signals and threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                previous[signum] = signal.signal(signum, lambda s, f: self.request_stop())
        try:
            while not self._stop.is_set():
                self.spin_once()
        finally:
            try:
                self.close()
            finally:
                for signum, handler in previous.items():
                    signal.signal(signum, handler)
        return self.stats()

    def running(self):
        """Return a context manager recording in a background thread while its block runs."""
        recorder = self

        class _Running:
            def __enter__(self):
                ready = threading.Event()
                failed = []

                def record():
                    # The storage (SQLite) must be used by the thread that opened it.
                    try:
                        recorder.start()
                    except BaseException as err:
                        failed.append(err)
                        return
                    finally:
                        ready.set()
                    recorder.run(handle_signals=False)

                recorder._thread = threading.Thread(target=record, name='bag-recorder',
                                                    daemon=True)
                recorder._thread.start()
                ready.wait()
                if failed:
                    recorder._thread.join()
                    recorder._thread = None
                    raise failed[0]
                return recorder

            def __exit__(self, *exc):
                recorder.stop()

        return _Running()

    def stop(self):
        """Stop a recorder run by :meth:`running` (or :meth:`run` elsewhere); return stats."""
        self.request_stop()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        elif not self._closed and self._writer is not None:
            self.close()
        return self.stats()

    def close(self):
        """Write every sample received so far, close the bag and leave the domain."""
        if self._closed or self._writer is None:
            return
        self._closed = True
        try:
            self._discover()
            while self._take_all():
                pass
        finally:
            lost = self._lost_samples()
            try:
                self._writer.close()
            except Exception as err:
                raise BagError(f'{self.output}: closing the bag failed: {err}') from None
            finally:
                self._leave()
        for name in self.requested:
            if name not in self.topics or not self.topics[name].count:
                self._warn(f'no message recorded on {name}')
        if lost:
            self._warn(f'{lost} sample(s) reported lost by DDS')
        self._say(f'bag {self.output} closed: {self.messages} messages on '
                  f'{sum(1 for t in self.topics.values() if t.count)} topics')

    def _leave(self):
        # Drop the entities in order: readers, then participant, then our domain.
        for topic in self.topics.values():
            topic.reader = topic.condition = None
        self._publications = self._publications_condition = None
        self._waitset = self._guard = None
        self._participant = None
        self._domain = None

    def stats(self):
        """Return ``{'messages': n, 'topics': {name: count}, 'warnings': [...]}``."""
        return {'messages': self.messages, 'output': self.output, 'storage': self.storage,
                'topics': {name: t.count for name, t in sorted(self.topics.items())},
                'warnings': list(self.warnings)}

    # -- one wake-up -----------------------------------------------------------------------------

    def spin_once(self, timeout_s=0.1):
        """Wait for data or discovery (at most ``timeout_s``), then record what is there."""
        from cyclonedds.util import duration

        self._waitset.wait(duration(seconds=timeout_s))
        self._guard.take()
        self._discover()
        self._take_all()
        now = time.monotonic()
        progress = self.progress_s > 0 and now >= self._next_progress
        if progress or now >= self._next_flush:
            _flush(self._writer)
            self._next_flush = now + self.flush_s
        if progress:
            # Printed after the flush: the messages counted here are on disk.
            self._say(f'recorded {self.messages} messages on '
                      f'{sum(1 for t in self.topics.values() if t.count)} topics')
            self._next_progress = now + self.progress_s

    def _selected(self, name):
        return not self.requested or name in self.requested

    def _discover(self):
        from cyclonedds.core import DDSException
        from katana_sm.ros.msg import message_class
        from katana_sm.ros.msg._base import dds_to_ros_name

        try:
            found = self._publications.take(N=256)
        except DDSException:
            return
        for sample in found:
            dds_name = getattr(sample, 'topic_name', None)
            if not isinstance(dds_name, str) or not dds_name.startswith('rt/'):
                # A publisher that went away (no name), services, actions, discovery info.
                continue
            name = dds_name[2:]
            self._publishers.setdefault(name, {})[str(sample.key)] = sample
            if not self._selected(name):
                continue
            try:
                ros_type = dds_to_ros_name(sample.type_name)
                msg_class = message_class(ros_type)
            except ValueError:
                self._warn(f'not recording {name}: its type {sample.type_name} is not a ROS '
                           'message type katana_sm knows', once=(name, sample.type_name))
                continue
            existing = self.topics.get(name)
            if existing is not None:
                if existing.msg_class is not msg_class:
                    self._warn(f'ignoring a publisher of {name} with type {ros_type}: the '
                               f'topic is recorded as {existing.msg_class.__ros_type__}',
                               once=(name, ros_type))
                continue
            self.topics[name] = self._subscribe(name, dds_name, msg_class)

    def _subscribe(self, name, dds_name, msg_class):
        from cyclonedds.qos import Policy, Qos
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        publishers = [s.qos for s in self._publishers.get(name, {}).values()]
        # As rosbag2 adapts its request to the offers: reliable or transient-local only
        # when every publisher is; history deep enough that nothing is dropped here.
        reliable = all(q[Policy.Reliability] != Policy.Reliability.BestEffort
                       for q in publishers)
        durable = bool(publishers) and all(
            q[Policy.Durability] == Policy.Durability.TransientLocal for q in publishers)
        qos = Qos(Policy.Reliability.Reliable(max_blocking_time=0) if reliable
                  else Policy.Reliability.BestEffort,
                  Policy.Durability.TransientLocal if durable else Policy.Durability.Volatile,
                  Policy.History.KeepAll,
                  Policy.ResourceLimits(max_samples=-1, max_instances=-1,
                                        max_samples_per_instance=-1),
                  Policy.DataRepresentation(use_cdrv0_representation=True),
                  Policy.Userdata(f'typehash={msg_class.__ros_type_hash__};'.encode('ascii')))
        reader = DataReader(self._participant, Topic(self._participant, dds_name, msg_class),
                            qos=qos)
        condition = self._read_condition(reader, self._mask)
        self._waitset.attach(condition)
        return _Topic(name, msg_class, reader, condition)

    def _take_all(self):
        """Take every sample waiting; write them in publication order; return how many."""
        from cyclonedds._clayer import ddspy_take

        batch = []
        for topic in self.topics.values():
            if topic.reader is None:
                continue
            while True:
                samples = ddspy_take(topic.reader._ref, self._mask, 256)
                if isinstance(samples, int) or not samples:
                    break
                batch.extend((info.source_timestamp, topic, data)
                             for data, info in samples if info.valid_data)
        if not batch:
            return 0
        received = time.time_ns()
        batch.sort(key=lambda item: item[0])
        for _, topic, data in batch:
            # Strictly increasing stamps keep this order when the bag is read back.
            stamp = max(received, self._last_stamp + 1)
            self._last_stamp = stamp
            self._write(topic, stamp, data)
        return len(batch)

    def _write(self, topic, stamp, data):
        if topic.connection is None:
            topic.connection = self._connect(topic)
        self._writer.write(topic.connection, stamp, bytes(data))
        topic.count += 1
        self.messages += 1

    def _connect(self, topic):
        """Add the topic to the bag with the QoS and type hash of its publishers."""
        reader = topic.reader
        profiles, hashes = [], []
        for handle in reader.get_matched_publications():
            endpoint = reader.get_matched_publication_data(handle)
            if endpoint is None:
                continue
            profiles.append(offered_qos(endpoint.qos, endpoint.key.bytes))
            hashes.append(announced_type_hash(endpoint.qos))
        ros_type = topic.msg_class.__ros_type__
        ours = topic.msg_class.__ros_type_hash__
        announced = next((h for h in hashes if h), '')
        if announced and announced != ours:
            self._warn(f'{topic.name}: its publisher announces type hash {announced} for '
                       f"{ros_type}, katana_sm has {ours}; recorded under the publisher's hash")
        msgdef, _ = self._store.generate_msgdef(ros_type, ros_version=2)
        return self._writer.add_connection(topic.name, ros_type, msgdef=msgdef,
                                           rihs01=announced or ours,
                                           serialization_format='cdr',
                                           offered_qos_profiles=profiles)

    def _lost_samples(self):
        lost = 0
        for topic in self.topics.values():
            if topic.reader is None:
                continue
            try:
                lost += topic.reader.get_sample_lost_status().total_count
                lost += topic.reader.get_sample_rejected_status().total_count
            except Exception:
                pass
        return lost

    def _say(self, text):
        self.log.write(f'[record] {text}\n')
        self.log.flush()

    def _warn(self, text, once=None):
        if once is not None:
            if once in self._warned:
                return
            self._warned.add(once)
        self.warnings.append(text)
        self._say('warning: ' + text)


# -- a recorder beside a node graph --------------------------------------------------------------


def record_graph(specs, output, storage='mcap', topics=(), env=None, **run_kwargs):
    """
    Run a node graph (:func:`katana_sm.ros.launcher.run_graph`) and record it to a bag.

    The recorder runs in this process: it joins the domain before the first node starts
    and closes the bag after the last one has stopped, so it loses nothing the nodes
    published once they had discovered it.

    :param env: the graph's extra environment; its ``ROS_DOMAIN_ID`` and
        ``KATANA_SM_DDS_RANGE`` apply to the recorder too.
    :param run_kwargs: passed to ``run_graph`` (``until``, ``timeout_s``, ...).
    :return: ``(exit code of run_graph, recorder stats)``.
    """
    from katana_sm.ros.launcher import run_graph

    environ = dict(os.environ, **(env or {}))
    recorder = BagRecorder(output, topics, storage, domain_id=dds_config.domain_id(environ),
                           config_xml=dds_config.config_xml(environ) or '',
                           progress_s=run_kwargs.pop('progress_s', 10.0))
    with recorder.running():
        code = run_graph(specs, env=env, **run_kwargs)
    return code, recorder.stats()


# -- command line ---------------------------------------------------------------------------------


def add_record_arguments(parser):
    """Add ``record``'s arguments to an argparse parser (for ``katana-sm record``)."""
    parser.add_argument('-o', '--output', required=True, metavar='BAG',
                        help='bag directory to create (must not exist)')
    parser.add_argument('-s', '--storage', choices=STORAGES, default=STORAGES[0],
                        help='storage plugin (default: mcap)')
    parser.add_argument('--domain-id', type=int, default=None,
                        help="ROS_DOMAIN_ID (default: the environment's)")
    parser.add_argument('--progress-s', type=float, default=1.0, metavar='S',
                        help="period of the 'recorded N messages' lines, 0 for none "
                             '(the N counted are on disk)')
    parser.add_argument('--flush-s', type=float, default=1.0, metavar='S',
                        help='how often completed data is put on disk (default 1 s)')
    parser.add_argument('topics', nargs='*', metavar='TOPIC',
                        help='topics to record (default: every topic that appears)')
    return parser


def run_record(args):
    """Run ``record`` from parsed arguments; return the exit code (2 for a bad bag path)."""
    try:
        recorder = BagRecorder(args.output, args.topics, args.storage, domain_id=args.domain_id,
                               progress_s=args.progress_s, flush_s=args.flush_s)
        recorder.start()
    except (BagError, names.RosArgsError, dds_config.DdsConfigError) as err:
        print(f'katana-sm record: error: {err}', file=sys.stderr)
        return 2
    what = ', '.join(recorder.requested) if recorder.requested else 'every topic'
    recorder._say(f'recording {what} on domain {recorder.domain_id} to {recorder.output} '
                  f'({recorder.storage}); Ctrl-C or SIGTERM stops')
    try:
        recorder.run()
    except BagError as err:
        print(f'katana-sm record: error: {err}', file=sys.stderr)
        return 1
    return 0


def record_main(argv=None):
    """``katana-sm record -o BAG [--storage mcap|sqlite3] [TOPIC ...]``."""
    parser = add_record_arguments(argparse.ArgumentParser(
        prog='katana-sm record', description='Record ROS 2 topics from DDS to a rosbag2 bag.'))
    return run_record(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(record_main())
