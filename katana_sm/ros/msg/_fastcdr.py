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
Hand-written CDR for the messages of every control cycle: JointState and Float64MultiArray.

cyclonedds's Python (de)serialiser walks a message field by field; for the two
types a controller reads and writes at 100 Hz that costs tens of microseconds
per message, much more on a core the cycle has just woken up. These functions
write and read the same bytes (XCDR1, little endian, as rmw_cyclonedds) with a
few ``struct`` calls. Anything else (XCDR2, big-endian input, an explicit buffer)
goes to cyclonedds's own machinery; a test checks the bytes against it and
against rosbags.
"""

import struct

_HEADER = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')


class _Writer:
    """Little-endian CDR body, aligned as XCDR1 (8 for doubles)."""

    __slots__ = ('parts', 'size')

    def __init__(self):
        self.parts = [_HEADER]
        self.size = 0

    def _pad(self, align):
        pad = -self.size % align
        if pad:
            self.parts.append(b'\x00' * pad)
            self.size += pad

    def raw(self, data, align):
        self._pad(align)
        self.parts.append(data)
        self.size += len(data)

    def u32(self, value):
        self.raw(_U32.pack(value), 4)

    def string(self, text):
        data = text.encode('utf-8') + b'\x00'
        self.u32(len(data))
        self.raw(data, 1)

    def doubles(self, values):
        self.u32(len(values))
        if len(values):
            self.raw(struct.pack(f'<{len(values)}d', *values), 8)

    def strings(self, texts):
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def header(self, header):
        self.raw(_TIME.pack(header.stamp.sec, header.stamp.nanosec), 4)
        self.string(header.frame_id)

    def getvalue(self):
        return b''.join(self.parts)


class _Reader:
    """Reads what :class:`_Writer` writes."""

    __slots__ = ('data', 'pos')

    def __init__(self, data):
        self.data = data
        self.pos = 4  # offsets count from the end of the encapsulation header

    def _align(self, align):
        self.pos += -(self.pos - 4) % align

    def u32(self):
        self._align(4)
        (value,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def string(self):
        n = self.u32()
        if n == 0 or self.pos + n > len(self.data):
            raise ValueError('bad CDR string length')
        text = bytes(self.data[self.pos:self.pos + n - 1]).decode('utf-8')
        self.pos += n
        return text

    def doubles(self):
        n = self.u32()
        if not n:
            return []
        self._align(8)
        values = list(struct.unpack_from(f'<{n}d', self.data, self.pos))
        self.pos += 8 * n
        return values

    def strings(self):
        n = self.u32()
        if n > len(self.data):
            raise ValueError('bad CDR sequence length')
        return [self.string() for _ in range(n)]

    def time(self, cls):
        self._align(4)
        sec, nanosec = _TIME.unpack_from(self.data, self.pos)
        self.pos += 8
        return cls(sec=sec, nanosec=nanosec)


def _install(cls, encode, decode):
    machinery_serialize = cls.serialize
    machinery_deserialize = cls.deserialize.__func__

    def serialize(self, buffer=None, endianness=None, use_version_2=None):
        if buffer is None and endianness is None and not use_version_2:
            return encode(self)
        return machinery_serialize(self, buffer=buffer, endianness=endianness,
                                   use_version_2=use_version_2)

    def deserialize(cls_, data, has_header=True, use_version_2=None):
        if has_header and not use_version_2 and bytes(data[:4]) == _HEADER:
            try:
                return decode(data)
            except (struct.error, ValueError, UnicodeDecodeError):
                pass  # let the machinery raise its own error about these bytes
        return machinery_deserialize(cls_, data, has_header=has_header,
                                     use_version_2=use_version_2)

    cls.serialize = serialize
    cls.deserialize = classmethod(deserialize)


def install(float64_multi_array, joint_state, header, time, layout, dimension):
    """Give the two message classes their hand-written (de)serialisers."""

    def encode_array(msg):
        w = _Writer()
        w.u32(len(msg.layout.dim))
        for dim in msg.layout.dim:
            w.string(dim.label)
            w.u32(dim.size)
            w.u32(dim.stride)
        w.u32(msg.layout.data_offset)
        w.doubles(msg.data)
        return w.getvalue()

    def decode_array(data):
        r = _Reader(data)
        dims = []
        for _ in range(r.u32()):
            label = r.string()
            dims.append(dimension(label=label, size=r.u32(), stride=r.u32()))
        return float64_multi_array(layout=layout(dim=dims, data_offset=r.u32()),
                                   data=r.doubles())

    def encode_state(msg):
        w = _Writer()
        w.header(msg.header)
        w.strings(msg.name)
        w.doubles(msg.position)
        w.doubles(msg.velocity)
        w.doubles(msg.effort)
        return w.getvalue()

    def decode_state(data):
        r = _Reader(data)
        stamp = r.time(time)
        head = header(stamp=stamp, frame_id=r.string())
        return joint_state(header=head, name=r.strings(), position=r.doubles(),
                           velocity=r.doubles(), effort=r.doubles())

    _install(float64_multi_array, encode_array, decode_array)
    _install(joint_state, encode_state, decode_state)
