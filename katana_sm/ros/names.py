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
The ROS 2 command line (``--ros-args``) and name resolution, for the DDS backend.

Follows rcl: ``-r``/``--remap`` ``[node:]from:=to`` (``__ns``, ``__node``/``__name``
included), ``-p``/``--param`` ``[node:]name:=yaml_value``, ``--params-file FILE``,
``--log-level [name:=]level``, several ``--ros-args`` sections, each ended by ``--``.
Topic names: ``/abs``, ``rel`` (gets the namespace), ``~/priv`` (gets the node's full
name), ``{node}``/``{ns}`` substitutions; remaps apply to the expanded name.
"""

import dataclasses
import re

import yaml


class RclYamlLoader(yaml.SafeLoader):
    """
    PyYAML's safe loader, reading plain scalars as rcl's parameter parser does.

    YAML 1.1 (PyYAML) reads ``1e-05`` and ``1E5`` as strings, since its floats need a
    dot; rcl_yaml_param_parser reads any plain scalar that ``strtod`` takes whole as a
    double, so ``-p vigilance:=1e-05`` is a float under rclpy. So is it here.
    """


RclYamlLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$'),
    list('-+0123456789.'))


def rcl_yaml_load(stream):
    """Parse YAML ``stream`` (text or file) with :class:`RclYamlLoader`."""
    return yaml.load(stream, Loader=RclYamlLoader)  # noqa: S506 (a SafeLoader subclass)


_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*$')
_LOG_LEVELS = ('debug', 'info', 'warn', 'warning', 'error', 'fatal', 'unset')
# Flags that take no value; rcl accepts them and they mean nothing to this backend.
_IGNORED_FLAGS = ('--enable-rosout-logs', '--disable-rosout-logs', '--enable-stdout-logs',
                  '--disable-stdout-logs', '--enable-external-lib-logs',
                  '--disable-external-lib-logs')


class RosArgsError(ValueError):
    """A bad ``--ros-args`` item or ROS name; the message names it."""


@dataclasses.dataclass
class RosArgs:
    """
    What ``--ros-args`` says for one process.

    :param remaps: ``(node or None, from, to)`` in command-line order, ``__ns`` and
        ``__node`` excluded.
    :param params: ``(node or None, name, value)`` from ``-p``, values parsed as YAML.
    :param params_files: ``--params-file`` paths in order.
    """

    namespace: str = None
    node_name: str = None
    remaps: list = dataclasses.field(default_factory=list)
    params: list = dataclasses.field(default_factory=list)
    params_files: list = dataclasses.field(default_factory=list)
    log_level: str = None
    other_args: list = dataclasses.field(default_factory=list)


def _split_target(item, flag):
    """Split ``[node:]a:=b`` into ``(node, a, b)``."""
    lhs, sep, rhs = item.partition(':=')
    if not sep or not lhs:
        raise RosArgsError(f"{flag} {item!r}: expected 'name:=value'")
    node = None
    if ':' in lhs:
        node, _, lhs = lhs.partition(':')
    return node, lhs, rhs


def parse_ros_args(argv):
    """
    Parse a command line's ROS arguments.

    :param argv: the arguments after the program name (``sys.argv[1:]``), or None.
    :return: a :class:`RosArgs`; arguments outside ``--ros-args`` go to ``other_args``.
    :raises RosArgsError: naming the first bad item.
    """
    out = RosArgs()
    items = list(argv or ())
    i = 0
    in_ros = False
    while i < len(items):
        item = items[i]
        i += 1
        if item == '--ros-args':
            in_ros = True
            continue
        if not in_ros:
            out.other_args.append(item)
            continue
        if item == '--':
            in_ros = False
            continue
        if item in _IGNORED_FLAGS:
            continue
        if item in ('-r', '--remap', '-p', '--param', '--params-file', '--log-level',
                    '-e', '--enclave'):
            if i >= len(items):
                raise RosArgsError(f'{item}: missing its value')
            value = items[i]
            i += 1
        else:
            raise RosArgsError(f'unknown ROS argument {item!r}')
        if item in ('-r', '--remap'):
            node, src, dst = _split_target(value, item)
            if src == '__ns':
                out.namespace = validate_namespace(dst)
            elif src in ('__node', '__name'):
                out.node_name = validate_node_name(dst)
            else:
                out.remaps.append((node, src, dst))
        elif item in ('-p', '--param'):
            node, name, text = _split_target(value, item)
            try:
                parsed = rcl_yaml_load(text) if text else ''
            except yaml.YAMLError as err:
                raise RosArgsError(f'{item} {value!r}: bad YAML value ({err})') from None
            out.params.append((node, name, parsed))
        elif item == '--params-file':
            out.params_files.append(value)
        elif item == '--log-level':
            level = value.rpartition(':=')[2].lower()
            if level not in _LOG_LEVELS:
                raise RosArgsError(f'--log-level {value!r}: expected one of {_LOG_LEVELS}')
            out.log_level = level
    return out


def validate_node_name(name):
    """Return ``name`` if it is a valid ROS node name, else raise :class:`RosArgsError`."""
    if not isinstance(name, str) or not _TOKEN.match(name):
        raise RosArgsError(f'node name {name!r}: letters, digits and _ only, '
                           'not starting with a digit')
    return name


def validate_namespace(namespace):
    """Return the absolute ``namespace`` (``/`` or ``/a/b``), or raise :class:`RosArgsError`."""
    if not isinstance(namespace, str) or not namespace.startswith('/'):
        raise RosArgsError(f'namespace {namespace!r}: must be absolute (start with /)')
    if namespace == '/':
        return namespace
    for token in namespace[1:].split('/'):
        if not _TOKEN.match(token):
            raise RosArgsError(f'namespace {namespace!r}: bad token {token!r}')
    return namespace


def _join(namespace, rest):
    return ('' if namespace == '/' else namespace) + '/' + rest


def fully_qualified_node_name(namespace, node_name):
    """Return ``/ns/name`` (``/name`` in the root namespace)."""
    return _join(namespace, node_name)


def expand_topic_name(name, namespace, node_name):
    """
    Expand a topic name to its fully qualified form, as rcl does.

    :param name: ``/abs``, ``rel/x``, ``~``, ``~/x``, with ``{node}``, ``{ns}``.
    :raises RosArgsError: for an invalid name.
    """
    if not isinstance(name, str) or not name:
        raise RosArgsError(f'topic name {name!r}: must be a non-empty string')
    expanded = name.replace('{node}', node_name)
    expanded = expanded.replace('{namespace}', namespace).replace('{ns}', namespace)
    if expanded == '~':
        expanded = fully_qualified_node_name(namespace, node_name)
    elif expanded.startswith('~/'):
        expanded = fully_qualified_node_name(namespace, node_name) + expanded[1:]
    elif not expanded.startswith('/'):
        expanded = _join(namespace, expanded)
    tokens = expanded[1:].split('/')
    if expanded.endswith('/') or not all(_TOKEN.match(t) for t in tokens):
        raise RosArgsError(f'topic name {name!r} (expanded {expanded!r}): tokens must be '
                           'letters, digits and _, not starting with a digit')
    return expanded


def resolve_topic_name(name, namespace, node_name, remaps=()):
    """
    Return the fully qualified topic after remapping (the first matching rule wins).

    :param remaps: ``(node or None, from, to)`` rules; a rule with a node applies only
        to that node.
    """
    expanded = expand_topic_name(name, namespace, node_name)
    for node, src, dst in remaps:
        if node is not None and node != node_name:
            continue
        if expand_topic_name(src, namespace, node_name) == expanded:
            return expand_topic_name(dst, namespace, node_name)
    return expanded


def dds_topic_name(fully_qualified):
    """Return the DDS topic of a ROS topic: ``/dsm/joint_states`` -> ``rt/dsm/joint_states``."""
    return 'rt' + fully_qualified


def normalize_type_name(name):
    """Return ``pkg/msg/Type`` for ``pkg/msg/Type`` or ``pkg/Type``; raise ValueError otherwise."""
    parts = str(name).split('/')
    if len(parts) == 2:
        parts.insert(1, 'msg')
    if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
        raise ValueError(f"message type {name!r}: expected 'pkg/msg/Type'")
    return '/'.join(parts)
