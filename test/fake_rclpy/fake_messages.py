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
Message classes shaped like rosidl_generator_py's, for the rclpy stand-in.

Built from rosbags' copy of the Jazzy definitions, with rclpy's Python types:
numeric sequences are ``array.array``, fixed-size numeric arrays ``numpy`` arrays,
``byte`` is ``bytes`` of length 1, ``string[]`` a list, constants class attributes.
Setters convert like rclpy's (a list or bytes given to a ``uint8[]`` becomes an array).
"""

import array
from collections import UserList
from collections.abc import Sequence, Set

import numpy as np
from rosbags.typesys import get_typestore, Stores

_STORE = get_typestore(Stores.ROS2_JAZZY)
_TYPECODES = {'float64': 'd', 'float32': 'f', 'int8': 'b', 'uint8': 'B', 'int16': 'h',
              'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q'}
_NUMPY = {'float64': np.float64, 'float32': np.float32, 'uint8': np.uint8, 'int32': np.int32}
_SCALAR_DEFAULTS = {'bool': False, 'string': '', 'byte': b'\x00', 'char': 0}
_CACHE = {}


def _scalar_default(base):
    if base in _SCALAR_DEFAULTS:
        return _SCALAR_DEFAULTS[base]
    return 0.0 if base.startswith('float') else 0


def _sequence_converter(code):
    """Convert like rclpy's setter: array.array as is, else a sequence of the right kind."""
    kind = float if code in 'df' else int

    def convert(value):
        if isinstance(value, array.array) and value.typecode == code:
            return value
        ok = (isinstance(value, (Sequence, Set, UserList)) and not isinstance(value, str)
              and all(isinstance(v, kind) and not isinstance(v, bool) for v in value))
        if not ok:
            raise AssertionError(f'must be a sequence with each value of type {kind.__name__!r}'
                                 f' (rclpy rejects {type(value).__name__})')
        return array.array(code, value)
    return convert


def _field_spec(desc):
    """Return (default factory, converter) for one field description from rosbags."""
    kind = desc[0].name
    if kind == 'BASE':
        base = desc[1][0]
        default = _scalar_default(base)
        return (lambda: default), None
    if kind == 'NAME':
        cls = message_class(desc[1])
        return cls, None
    (inner, length) = desc[1]
    if inner[0].name == 'BASE' and inner[1][0] in _TYPECODES:
        base = inner[1][0]
        if kind == 'ARRAY':
            dtype = _NUMPY.get(base, np.float64)
            return (lambda: np.zeros(length, dtype=dtype)), (lambda v: np.asarray(v, dtype))
        code = _TYPECODES[base]
        return (lambda: array.array(code)), _sequence_converter(code)
    if inner[0].name == 'NAME':
        cls = message_class(inner[1])
        if kind == 'ARRAY':
            return (lambda: [cls() for _ in range(length)]), list
        return list, list
    default = _scalar_default(inner[1][0])
    if kind == 'ARRAY':
        return (lambda: [default] * length), list
    return list, list


def _make(ros_name):
    consts, fields = _STORE.fielddefs[ros_name]
    package, _, type_name = ros_name.split('/')
    specs = {name: _field_spec(desc) for name, desc in fields}
    slots = tuple('_' + name for name in specs)

    def __init__(self, **kwargs):
        unknown = set(kwargs) - set(specs)
        if unknown:
            raise AssertionError('Invalid arguments passed to constructor: '
                                 + ', '.join(sorted(unknown)))
        for name, (factory, _) in specs.items():
            setattr(self, name, kwargs[name] if name in kwargs else factory())

    def __eq__(self, other):
        if not isinstance(other, self.__class__):
            return False
        return all(np.array_equal(getattr(self, n), getattr(other, n))
                   if isinstance(getattr(self, n), np.ndarray) else
                   getattr(self, n) == getattr(other, n) for n in specs)

    def __repr__(self):
        inner = ', '.join(f'{n}={getattr(self, n)!r}' for n in specs)
        return f'{package}.msg.{type_name}({inner})'

    def make_property(name, convert):
        def get(self):
            return getattr(self, '_' + name)

        def put(self, value):
            setattr(self, '_' + name, convert(value) if convert else value)
        return property(get, put)

    namespace = {'__slots__': slots, '__init__': __init__, '__eq__': __eq__,
                 '__repr__': __repr__, '__module__': f'{package}.msg',
                 'get_fields_and_field_types': classmethod(
                     lambda cls: {n: str(d) for n, d in fields})}
    for name, (_, convert) in specs.items():
        namespace[name] = make_property(name, convert)
    for const_name, base, value in consts:
        namespace[const_name] = bytes([value]) if base == 'byte' else value
    return type(type_name, (), namespace)


def message_class(ros_name):
    """Return the class of ``pkg/msg/Type``, building it (and its fields' types) once."""
    if ros_name not in _CACHE:
        _CACHE[ros_name] = _make(ros_name)
    return _CACHE[ros_name]


def package_namespace(package):
    """Return ``{Type: class}`` for every message of ``package`` in rosbags' Jazzy store."""
    prefix = package + '/msg/'
    return {name[len(prefix):]: message_class(name) for name in _STORE.fielddefs
            if name.startswith(prefix)}
