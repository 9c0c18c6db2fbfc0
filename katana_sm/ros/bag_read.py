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
Read a rosbag2 bag, ours or one ``ros2 bag record`` wrote, and survive a damaged one.

:func:`open_bag` takes a bag directory or one ``.mcap`` or ``.db3`` file and reads it
with ``rosbags``. What rosbags cannot read (no ``metadata.yaml``, an MCAP file without
its summary or cut inside a record) is read file by file: SQLite with rosbags, MCAP from
its start with ``mcap``'s stream reader, and the chunk a cut falls in by our own framing;
every complete message is kept and :attr:`Bag.warnings` says what was lost
(docs/middleware.md, "Recording bags"). What cannot be read raises :class:`BagError`.
Only ``rosbags`` and ``mcap`` are needed (no ROS): analysis runs anywhere.
"""

import dataclasses
import io
import os
import struct

import yaml

MCAP_MAGIC = b'\x89MCAP0\r\n'
#: MCAP record opcodes (MCAP specification, "Records").
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x03, 0x04, 0x05, 0x06


class BagError(RuntimeError):
    """A bag cannot be read (or written); the message names the path and says why."""


@dataclasses.dataclass
class BagTopic:
    """One topic of a bag (``type_hash`` ``''`` when the bag has none, as Humble's)."""

    name: str
    msgtype: str
    type_hash: str = ''
    count: int = 0
    serialization_format: str = 'cdr'
    offered_qos_profiles: list = dataclasses.field(default_factory=list)


class Bag:
    """An open bag (:func:`open_bag`): topics, messages by receive time, warnings."""

    def __init__(self, path, storage, topics, messages, warnings, closer=None):
        self.path = str(path)
        self.storage = storage
        self.topics = topics
        self.warnings = list(warnings)
        self._messages = messages
        self._closer = closer

    def messages(self, topics=None):
        """Yield ``(topic, log_time_ns, cdr_bytes)``; a read error ends it with a warning."""
        count = 0
        try:
            for message in self._messages(None if topics is None else set(topics)):
                count += 1
                yield message
        except Exception as err:  # rosbags' ReaderError, decompressors' own errors, ...
            self.warnings.append(f'{self.path}: reading stopped after {count} messages: '
                                 f'{type(err).__name__}: {err}')

    def close(self):
        if self._closer is not None:
            closer, self._closer = self._closer, None
            closer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_bag(path):
    """Open a rosbag2 bag (directory, ``.mcap`` or ``.db3``); BagError if nothing is readable."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise BagError(f'{path}: no such bag (neither a directory nor a file)')
    try:
        return _open_with_rosbags(path)
    except BagError:
        raise
    except Exception as err:  # rosbags raises ReaderError, FileNotFoundError, ...
        reason = f'{type(err).__name__}: {err}'
    return _open_by_scanning(path, reason)


def _open_with_rosbags(path):
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.metadata import dump_qos_v9

    reader = Reader(path)
    reader.open()
    try:
        topics = {}
        for conn in reader.connections:
            found = topics.get(conn.topic)
            if found is not None and found.msgtype != conn.msgtype:
                raise BagError(f'{path}: topic {conn.topic} has two types in the bag, '
                               f'{found.msgtype} and {conn.msgtype}')
            if found is None:
                topics[conn.topic] = BagTopic(
                    conn.topic, conn.msgtype, conn.digest or '', conn.msgcount,
                    getattr(conn.ext, 'serialization_format', 'cdr'),
                    dump_qos_v9(list(getattr(conn.ext, 'offered_qos_profiles', []))))
            else:
                found.count += conn.msgcount
        storage = _storage_identifier(path)
    except BaseException:
        reader.close()
        raise

    def messages(wanted):
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if conns:
            for conn, stamp, data in reader.messages(connections=conns):
                yield conn.topic, stamp, bytes(data)

    return Bag(path, storage, topics, messages, [], reader.close)


def _storage_identifier(path):
    if os.path.isfile(path):
        return 'mcap' if path.endswith('.mcap') else 'sqlite3'
    try:
        with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as stream:
            info = yaml.safe_load(stream)['rosbag2_bagfile_information']
        return str(info.get('storage_identifier', ''))
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return ''


def _read_sqlite3(file):
    """Return ``(topics, messages, None)`` of one SQLite file, read by rosbags (immutable)."""
    try:
        with _open_with_rosbags(file) as bag:
            return bag.topics, list(bag._messages(None)), None
    except BagError:
        raise
    except Exception as err:
        raise BagError(f'{file}: not a readable SQLite bag ({type(err).__name__}: '
                       f'{err})') from None


def _open_by_scanning(path, reason):
    files = ([path] if os.path.isfile(path) else
             [os.path.join(path, n) for n in sorted(os.listdir(path))
              if n.endswith(('.mcap', '.db3'))])
    if not files:
        raise BagError(f'{path}: not a rosbag2 bag: no readable metadata.yaml and no .mcap '
                       f'or .db3 file ({reason})')
    topics, messages, kinds = {}, [], set()
    warnings = [f'{path}: not readable as a complete bag ({reason}); scanned its storage '
                'files instead']
    for file in files:
        sqlite = file.endswith('.db3')
        kinds.add('sqlite3' if sqlite else 'mcap')
        file_topics, file_messages, problem = (_read_sqlite3 if sqlite else _scan_mcap)(file)
        if problem:
            warnings.append(f'{file}: {problem}; kept the {len(file_messages)} complete '
                            'messages before it')
        for topic in file_topics.values():
            found = topics.get(topic.name)
            if found is not None and found.msgtype != topic.msgtype:
                raise BagError(f'{path}: topic {topic.name} has two types in the bag, '
                               f'{found.msgtype} and {topic.msgtype}')
            topics.setdefault(topic.name, topic)
        messages.extend(file_messages)
    messages.sort(key=lambda m: m[1])  # stable: equal stamps keep their file order
    for topic in topics.values():
        topic.count = 0
    for name, _, _ in messages:
        topics[name].count += 1

    def iterate(wanted):
        return (m for m in messages if wanted is None or m[0] in wanted)

    return Bag(path, kinds.pop() if len(kinds) == 1 else 'mixed', topics, iterate, warnings)


def _qos_list(text):
    try:
        loaded = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return loaded if isinstance(loaded, list) else []


def _scan_mcap(file):
    """Return ``(topics, messages, problem)`` from an MCAP file read from its start."""
    from mcap.exceptions import EndOfFile, InvalidMagic
    from mcap.records import Channel, Chunk, Footer, Message, Schema
    from mcap.stream_reader import breakup_chunk, StreamReader

    schemas, channels, messages = {}, {}, []

    def keep(record):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            messages.append((record.channel_id, record.log_time, bytes(record.data)))

    problem = None
    with open(file, 'rb') as stream:
        end = 0
        try:
            for record in StreamReader(stream, emit_chunks=True).records:
                if isinstance(record, Footer):
                    break
                if isinstance(record, Chunk):
                    try:
                        chunk_records = breakup_chunk(record)
                    except Exception as err:  # decompressors raise their own error types
                        problem = (f'a chunk at byte {end} cannot be read '
                                   f'({type(err).__name__}: {err})')
                        break
                    for inner in chunk_records:
                        keep(inner)
                else:
                    keep(record)
                end = stream.tell()
        except InvalidMagic:
            raise BagError(f'{file}: not an MCAP file (its first bytes are not the MCAP '
                           'magic)') from None
        except (EndOfFile, struct.error):
            # mcap's reader stops at a record whose bytes run out, before yielding it.
            end = max(end, len(MCAP_MAGIC))
            if end >= os.path.getsize(file):
                problem = 'ends after a whole record, without the footer (never closed)'
            else:
                problem = f'ends inside a record that starts at byte {end}'
                for record in _cut_chunk_records(file, end):
                    keep(record)
        except Exception as err:  # a malformed record: what came before it stands
            problem = f'a record after byte {end} is malformed ({type(err).__name__}: {err})'
    topics = {}
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        meta = dict(channel.metadata)
        topics.setdefault(channel.topic, BagTopic(
            channel.topic, schema.name if schema is not None else '',
            meta.get('topic_type_hash', ''), 0, channel.message_encoding,
            _qos_list(meta.get('offered_qos_profiles', ''))))
    named = [(channels[cid].topic, stamp, payload) for cid, stamp, payload in messages
             if cid in channels]
    return topics, named, problem


def _cut_chunk_records(file, start):
    """Return the whole records of the uncompressed chunk the file's end cuts (no library can)."""
    from mcap.data_stream import ReadDataStream
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Message, Schema

    with open(file, 'rb') as stream:
        stream.seek(start)
        data = stream.read()
    head = ReadDataStream(io.BytesIO(data))
    try:
        if head.read1() != _OP_CHUNK:
            return []
        head.read8()  # the chunk's length, past the cut
        head.read(8 + 8 + 8 + 4)  # message start and end time, uncompressed size and CRC
        if head.read_prefixed_string() != '':
            return []  # a compressed chunk cut short cannot be decompressed
        head.read8()  # the records' length, past the cut too
    except (EndOfFile, struct.error):
        return []
    inner = ReadDataStream(io.BytesIO(data[head.count:]))
    records = []
    parsers = {_OP_SCHEMA: Schema.read, _OP_CHANNEL: Channel.read}
    try:
        while True:
            opcode = inner.read1()
            length = inner.read8()
            body = inner.read(length)
            if len(body) < length:
                break  # the record the cut falls in
            if opcode == _OP_MESSAGE:
                records.append(Message.read(ReadDataStream(io.BytesIO(body)), length))
            elif opcode in parsers:
                records.append(parsers[opcode](ReadDataStream(io.BytesIO(body))))
    except (EndOfFile, struct.error):
        pass
    return records
