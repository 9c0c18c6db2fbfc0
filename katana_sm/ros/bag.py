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
Record ROS 2 topics into a rosbag2 bag through rclpy: ``ros2 bag record`` from the wheels.

:class:`BagRecorder` is an rclpy node in a context of its own (loopback unless opted out)
that subscribes with ``raw=True`` to every topic asked for whose type is installed, and
writes with ``rosbags`` what Jazzy's recorder writes (docs/middleware.md, "Recording
bags"). ``python -m katana_sm.ros.bag -o BAG [--storage mcap|sqlite3] [TOPIC ...]`` is
what ``katana-sm record`` runs.
"""

import argparse
import contextlib
import dataclasses
import io
import os
import signal
import sys
import threading
import time

from katana_sm.ros import dds_config
from katana_sm.ros.bag_read import BagError

STORAGES = ('mcap', 'sqlite3')  # the first is the default, as on Jazzy
BAG_VERSION = 9  # the metadata version Jazzy writes
_NS = 1_000_000_000
#: RMW_DURATION_INFINITE split into sec/nsec, as rosbag2 writes an infinite duration.
_INFINITE_NS = 9223372036 * _NS + 854775807
_BATCH = 4096  # callbacks run per wake-up at the most before the batch is written
CLOSE_DRAIN_S = 1.0  # how long closing goes on taking what arrives (s)
NODE_NAME = 'katana_sm_recorder'


def _duration(duration):
    from rosbags.interfaces import QosTime
    ns = _INFINITE_NS if duration is None else int(duration.nanoseconds)
    ns = min(max(ns, 0), _INFINITE_NS)
    return QosTime(ns // _NS, ns % _NS)


def offered_qos(profile):
    """Return an rclpy QoS profile (a discovered publisher's) as rosbags' ``Qos``."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability)

    def same_name(enum, policy):
        return getattr(enum, policy.name, enum.UNKNOWN)

    return Qos(same_name(QosHistory, profile.history), int(profile.depth),
               same_name(QosReliability, profile.reliability),
               same_name(QosDurability, profile.durability),
               _duration(profile.deadline), _duration(profile.lifespan),
               same_name(QosLiveliness, profile.liveliness),
               _duration(profile.liveliness_lease_duration),
               bool(profile.avoid_ros_namespace_conventions))


def _writer_class():
    """Return a rosbags ``Writer`` whose MCAP channels also carry ``topic_type_hash``."""
    from rosbags.rosbag2 import StoragePlugin, storage_mcap as mcap, Writer

    class JazzyMcapWriter(mcap.McapWriter):
        def add_connection(self, connection, offered_qos_profiles):
            metadata = io.BytesIO()
            for text in ('offered_qos_profiles', offered_qos_profiles,
                         'topic_type_hash', connection.digest):
                mcap.write_string(metadata, text)
            self.channels.append(mcap.Channel(connection.id, connection.msgtype,
                                              connection.topic,
                                              connection.ext.serialization_format,
                                              metadata.getvalue()))
            self.channel_stats[connection.id] = 0
            mcap.write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    class JazzyWriter(Writer):
        STORAGE_PLUGINS = dict(Writer.STORAGE_PLUGINS)
        STORAGE_PLUGINS[StoragePlugin.MCAP] = JazzyMcapWriter

    return JazzyWriter


def _flush(writer):
    # Put what the writer holds on disk (close the MCAP chunk, commit SQLite).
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


class _Topic:
    # One recorded topic; its bag connection is made at its first message.

    def __init__(self, name, ros_type):
        self.name = name
        self.ros_type = ros_type
        self.subscription = None
        self.connection = None
        self.count = 0


def normalize_topic(name):
    """Return the absolute form of a topic name (``a/b`` -> ``/a/b``); BagError if invalid."""
    text = str(name)
    full = text if text.startswith('/') else '/' + text
    tokens = full[1:].split('/')
    if full.endswith('/') or not all(t and (t[0].isalpha() or t[0] == '_') and
                                     all(c.isalnum() or c == '_' for c in t) for t in tokens):
        raise BagError(f'topic {name!r}: not a ROS topic name (tokens of letters, digits and _, '
                       'not starting with a digit)')
    return full


def recording_qos(offers):
    """Return keep-all QoS, reliable unless a publisher is best effort, latched if all are."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = all(q.reliability != ReliabilityPolicy.BEST_EFFORT for q in offers)
    durable = bool(offers) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE)


class BagRecorder:
    """
    Record ROS 2 topics into a new rosbag2 bag ``output``, through an rclpy node of its own.

    :param topics: names to record; empty: every non-hidden topic that appears.
    :param progress_s: period of the ``recorded N messages`` lines (0: none); ``flush_s``:
        how often data reaches the disk; ``discovery_s``: how often the graph is looked at.

    :meth:`run` records until :meth:`request_stop`, SIGINT or SIGTERM; ``with
    recorder.running():`` records in a background thread.
    """

    def __init__(self, output, topics=(), storage='mcap', domain_id=None, log=None,
                 progress_s=1.0, flush_s=1.0, discovery_s=0.2):
        if storage not in STORAGES:
            raise BagError(f'storage {storage!r}: expected one of {", ".join(STORAGES)}')
        self.output = os.fspath(output)
        if os.path.exists(self.output):
            raise BagError(f'{self.output}: exists already; a bag is never overwritten')
        self.requested = [normalize_topic(t) for t in topics]
        self.storage = storage
        self.domain_id = dds_config.domain_id() if domain_id is None else int(domain_id)
        self.log = log or sys.stderr
        self.progress_s = float(progress_s)
        self.flush_s = float(flush_s)
        self.discovery_s = float(discovery_s)
        if not self.progress_s >= 0 or not self.flush_s > 0 or not self.discovery_s > 0:
            raise BagError(f'progress_s must be >= 0, flush_s and discovery_s > 0, got '
                           f'{progress_s!r}, {flush_s!r} and {discovery_s!r}')
        self.topics = {}
        self.messages = 0
        self.warnings = []
        self._warned = set()
        self._stop = threading.Event()
        self._thread = None
        self._writer = None
        self._context = None
        self._closed = False
        self._pending = []
        self._taken = 0
        self._lost = 0
        self._last_stamp = 0

    def start(self):
        """Join the domain and create the bag; safe to call twice."""
        if self._writer is not None:
            return self
        from katana_sm.ros import interface
        missing = interface.rclpy_missing()
        if missing:
            raise BagError(f'recording needs rclpy: {missing}')
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.typesys import get_typestore, Stores

        plugin = StoragePlugin.MCAP if self.storage == 'mcap' else StoragePlugin.SQLITE3
        try:
            writer = _writer_class()(self.output, version=BAG_VERSION, storage_plugin=plugin)
            writer.open()
        except Exception as err:
            raise BagError(f'{self.output}: cannot create the bag: {err}') from None
        # Fast DDS reads its profile when this process makes its first participant.
        dds_config.apply_to_this_process()
        self._context = rclpy.Context()
        rclpy.init(args=[], context=self._context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self._node = Node(NODE_NAME, context=self._context,
                          start_parameter_services=False, enable_rosout=False)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._store = get_typestore(Stores.ROS2_JAZZY)
        self._writer = writer
        now = time.monotonic()
        self._next_progress = now + self.progress_s
        self._next_flush = now + self.flush_s
        self._next_discovery = now
        return self

    def request_stop(self):
        """Make :meth:`run` finish: safe from signal handlers and other threads."""
        self._stop.set()
        executor = getattr(self, '_executor', None)
        if executor is not None:
            executor.wake()

    def run(self, handle_signals=True):
        """Record until :meth:`request_stop` (or SIGINT/SIGTERM), close the bag; return stats."""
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

    @contextlib.contextmanager
    def running(self):
        """Record in a background thread while the ``with`` block runs; yield the recorder."""
        ready, failed = threading.Event(), []

        def record():
            # The storage (SQLite) must be used by the thread that opened it.
            try:
                self.start()
            except BaseException as err:
                failed.append(err)
                return
            finally:
                ready.set()
            self.run(handle_signals=False)

        self._thread = threading.Thread(target=record, name='bag-recorder', daemon=True)
        self._thread.start()
        ready.wait()
        if failed:
            self._thread.join()
            self._thread = None
            raise failed[0]
        try:
            yield self
        finally:
            self.stop()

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
        """Write what has been received (for at most ``CLOSE_DRAIN_S`` more), close the bag."""
        if self._closed or self._writer is None:
            return
        self._closed = True
        try:
            self._discover()
            # What has arrived, within a bound (a publisher may never stop sending).
            end = time.monotonic() + CLOSE_DRAIN_S
            while self._take(0.05) and time.monotonic() < end:
                pass
            self._write_pending()
        finally:
            try:
                self._writer.close()
            except Exception as err:
                raise BagError(f'{self.output}: closing the bag failed: {err}') from None
            finally:
                self._leave()
        for name in self.requested:
            if name not in self.topics or not self.topics[name].count:
                self._warn(f'no message recorded on {name}')
        if self._lost:
            self._warn(f'{self._lost} message(s) reported lost by the middleware')
        self._say(f'bag {self.output} closed: {self.messages} messages on '
                  f'{sum(1 for t in self.topics.values() if t.count)} topics')

    def _leave(self):
        import rclpy
        self._executor.shutdown(timeout_sec=1.0)
        self._node.destroy_node()
        rclpy.try_shutdown(context=self._context)

    def stats(self):
        """Return ``{'messages': n, 'topics': {name: count}, 'warnings': [...]}``."""
        return {'messages': self.messages, 'output': self.output, 'storage': self.storage,
                'topics': {name: t.count for name, t in sorted(self.topics.items())},
                'warnings': list(self.warnings)}

    def spin_once(self, timeout_s=0.1):
        """Wait for messages (at most ``timeout_s``), then record what is there."""
        now = time.monotonic()
        if now >= self._next_discovery:
            self._discover()
            self._next_discovery = now + self.discovery_s
        self._take(min(timeout_s, max(0.0, self._next_discovery - now)))
        self._write_pending()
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

    def _take(self, timeout_s):
        """Run the callbacks ready within ``timeout_s`` (up to a batch); return how many."""
        before = self._taken
        self._executor.spin_once(timeout_sec=timeout_s)
        while self._taken > before and self._taken - before < _BATCH:
            taken = self._taken
            self._executor.spin_once(timeout_sec=0.0)
            if self._taken == taken:
                break
        return self._taken - before

    def _selected(self, name):
        from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
        if self.requested:
            return name in self.requested
        return not topic_or_service_is_hidden(name)

    def _discover(self):
        from katana_sm.ros.interface import message_type

        for name, types in self._node.get_topic_names_and_types():
            if name in self.topics or not self._selected(name):
                continue
            publishers = self._node.get_publishers_info_by_topic(name)
            if not publishers:
                # Seen through its subscribers only: a reader made now would be volatile,
                # and a transient-local publisher's history (an arm's hands) lost.
                continue
            if len(types) != 1:
                self._warn(f'not recording {name}: its publishers disagree on its type '
                           f'({", ".join(types)})', once=(name, tuple(types)))
                continue
            try:
                msg_class = message_type(types[0])
            except ValueError:
                self._warn(f'not recording {name}: its type {types[0]} cannot be imported '
                           'here (rclpy has no generic subscription; install the package '
                           'that defines it)', once=(name, types[0]))
                continue
            self.topics[name] = self._subscribe(name, types[0], msg_class, publishers)

    def _subscribe(self, name, ros_type, msg_class, publishers):
        from rclpy.event_handler import SubscriptionEventCallbacks

        qos = recording_qos([info.qos_profile for info in publishers])
        topic = _Topic(name, ros_type)

        def keep(data, info):
            self._taken += 1
            self._pending.append((info.get('source_timestamp', 0), len(self._pending),
                                  info.get('received_timestamp', 0), topic, data))

        def on_message(data, info):
            keep(data, info)
            # Take what else waits now: the executor rebuilds its wait set for each message
            # (about 3k messages/s here instead of tens of k).
            subscription = topic.subscription
            with subscription.handle:
                for _ in range(_BATCH):
                    taken = subscription.handle.take_message(subscription.msg_type, True)
                    if taken is None:
                        break
                    keep(*taken)

        def on_lost(event):
            self._lost += int(event.total_count_change)

        try:
            topic.subscription = self._node.create_subscription(
                msg_class, name, on_message, qos, raw=True,
                event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost))
        except Exception:  # a middleware without the message-lost event
            topic.subscription = self._node.create_subscription(msg_class, name, on_message,
                                                                qos, raw=True)
        return topic

    def _write_pending(self):
        if not self._pending:
            return
        batch, self._pending = self._pending, []
        batch.sort(key=lambda item: item[:2])
        for _, _, received, topic, data in batch:
            # Strictly increasing stamps keep this order when the bag is read back.
            stamp = max(int(received) or time.time_ns(), self._last_stamp + 1)
            self._last_stamp = stamp
            if topic.connection is None:
                topic.connection = self._connect(topic)
            self._writer.write(topic.connection, stamp, bytes(data))
            topic.count += 1
            self.messages += 1

    def _connect(self, topic):
        # Add the topic to the bag with the QoS and type hash of its publishers.
        infos = self._node.get_publishers_info_by_topic(topic.name)
        profiles = [offered_qos(info.qos_profile) for info in infos]
        announced = {str(info.topic_type_hash) for info in infos} - {'INVALID'}
        try:
            msgdef, _ = self._store.generate_msgdef(topic.ros_type, ros_version=2)
            ours = self._store.hash_rihs01(topic.ros_type)
        except Exception:  # not one of Jazzy's standard types: no definition to store
            msgdef, ours = '', ''
            self._warn(f'{topic.name}: {topic.ros_type} is not a type rosbags knows; '
                       'recorded without its definition', once=(topic.name, 'msgdef'))
        digest = sorted(announced)[0] if announced else ours
        if len(announced) > 1:
            self._warn(f'{topic.name}: its publishers announce different type hashes '
                       f'({", ".join(sorted(announced))}); recorded under {digest}')
        elif announced and ours and digest != ours:
            self._warn(f'{topic.name}: its publisher announces type hash {digest} for '
                       f"{topic.ros_type}, Jazzy's is {ours}; recorded under the publisher's")
        return self._writer.add_connection(topic.name, topic.ros_type, msgdef=msgdef,
                                           rihs01=digest, serialization_format='cdr',
                                           offered_qos_profiles=profiles)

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


def _waiting_also_for(spec, node):
    # The task's wait_for_nodes (its last -p word, as the node reads it) and one more.
    others = tuple((k, v) for k, v in spec.parameters if k != 'wait_for_nodes')
    names = list(dict(spec.parameters).get('wait_for_nodes', ()))
    return dataclasses.replace(spec, parameters=others + (('wait_for_nodes', names + [node]),))


def record_graph(specs, output, storage='mcap', topics=(), env=None, **run_kwargs):
    """
    Run a graph (``launcher.run_graph``) recorded from here; return ``(code, stats)``.

    Recording every topic, the reaching task waits for the recorder to subscribe before
    its first evaluation (its ``wait_for_nodes``).
    """
    from katana_sm.ros.launcher import run_graph

    if not topics:
        specs = [_waiting_also_for(s, NODE_NAME)
                 if s.module == 'katana_sm.nodes.reaching_task' else s for s in specs]

    environ = dict(os.environ, **(env or {}))
    if dds_config.RANGE_ENV in environ:
        os.environ[dds_config.RANGE_ENV] = environ[dds_config.RANGE_ENV]
    recorder = BagRecorder(output, topics, storage, domain_id=dds_config.domain_id(environ),
                           progress_s=run_kwargs.pop('progress_s', 10.0))
    with recorder.running():
        code = run_graph(specs, env=env, **run_kwargs)
    return code, recorder.stats()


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
    except (BagError, dds_config.DdsConfigError) as err:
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
        prog='katana-sm record', description='Record ROS 2 topics to a rosbag2 bag.'))
    return run_record(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(record_main())
