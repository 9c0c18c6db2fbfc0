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
Parameters: ROS 2 params files, typed declarations, and the core's config dataclasses.

rclpy reads the params files a node is started with; the lock-step harness and the graph
descriptions read the same files here, so a file in ``config/`` means the same to both
(node keys fully qualified or with ``/**``, ``/*`` wildcards; nested keys are dotted
names; the last entry wins). A declared parameter's type is its default's: bool, int,
float (an integer is accepted), str, or a list of one of those. Unknown names and values
of the wrong type raise :class:`~katana_sm.core.config.ConfigError` naming the key.
"""

import re

from katana_sm.core.config import as_dict, ConfigError, override

import yaml

_SCALARS = (bool, int, float, str)
_KIND_NAMES = {bool: 'a bool', int: 'an integer', float: 'a float', str: 'a string'}


class RclYamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e-05`` as a float as rcl's parser does (strtod)."""


RclYamlLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$'),
    list('-+0123456789.'))


def _node_pattern(key):
    """Return a regex for a params-file node key (``/**``, ``/*`` wildcards, as rcl)."""
    parts = []
    for token in key.lstrip('/').split('/'):
        if token == '**':
            parts.append('(?:/[^/]+)*')
        elif token == '*':
            parts.append('/[^/]+')
        else:
            parts.append(re.escape('/' + token).replace(r'\*', '[^/]*'))
    return re.compile(''.join(parts) + '$')


def _flatten(values, prefix, out):
    for name, value in values.items():
        if isinstance(value, dict):
            _flatten(value, f'{prefix}{name}.', out)
        else:
            out[f'{prefix}{name}'] = value
    return out


def read_params_file(path):
    """Return ``{node_key: {dotted_name: value}}``; ConfigError for a missing or bad file."""
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.load(stream, Loader=RclYamlLoader)  # noqa: S506 (a SafeLoader)
    except OSError as err:
        raise ConfigError(str(path), f'cannot read params file: {err.strerror}') from None
    except yaml.YAMLError as err:
        raise ConfigError(str(path), f'not valid YAML: {err}') from None
    if document is None:
        return {}
    if not isinstance(document, dict):
        raise ConfigError(str(path), 'a params file maps node names to ros__parameters')
    sections = {}
    for node_key, entry in document.items():
        if not isinstance(entry, dict) or set(entry) != {'ros__parameters'}:
            raise ConfigError(f'{path}: {node_key}',
                              "expected exactly one key, 'ros__parameters'")
        values = entry['ros__parameters'] or {}
        if not isinstance(values, dict):
            raise ConfigError(f'{path}: {node_key}', 'ros__parameters must be a mapping')
        sections[str(node_key)] = _flatten(values, '', {})
    return sections


def load_params_file(path, fully_qualified_name):
    """Return ``{dotted_name: value}`` for one node (e.g. ``/dsm/dsm_controller``)."""
    out = {}
    for node_key, values in read_params_file(path).items():
        if _node_pattern(node_key).match(fully_qualified_name):
            out.update(values)
    return out


def _check_scalar(key, value, kind):
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ConfigError(key, f'expected {_KIND_NAMES[kind]}, got {value!r}')
    return value


def check_value(key, value, default):
    """Return ``value`` checked against the type of ``default``; ConfigError naming ``key``."""
    if isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(key, f'expected a list, got {value!r}')
        kinds = {type(v) for v in default}
        if len(kinds) > 1:
            raise ConfigError(key, f'default {default!r} mixes types')
        if not kinds:
            kinds = {type(v) for v in value}
            if len(kinds) > 1 or not kinds <= set(_SCALARS):
                raise ConfigError(key, f'expected a list of one scalar type, got {value!r}')
        (kind,) = kinds or {str}
        return [_check_scalar(key, v, kind) for v in value]
    if default is None or not isinstance(default, _SCALARS):
        raise ConfigError(key, f'cannot declare a parameter with default {default!r}: '
                          'give a bool, int, float, str or a list of one of those')
    return _check_scalar(key, value, type(default))


class ParameterTable:
    """
    The declared parameters of one node and the overrides it was started with.

    :param overrides: ``{name: value}`` from params files and ``-p``.
    :param ignored: names never reported as unknown (the middleware's own parameters).
    """

    def __init__(self, overrides, ignored=()):
        self.overrides = dict(overrides)
        self.ignored = frozenset(ignored)
        self.values = {}

    def declare(self, name, default):
        """Declare ``name`` with ``default``; return its value (override or default)."""
        if name in self.values:
            raise ConfigError(name, 'declared twice')
        default = list(default) if isinstance(default, tuple) else default
        value = check_value(name, default, default)
        if name in self.overrides:
            value = check_value(name, self.overrides[name], value)
        self.values[name] = value
        return value

    def check_unknown(self):
        """Raise :class:`ConfigError` for the first override that was never declared."""
        unknown = sorted(set(self.overrides) - set(self.values) - self.ignored)
        if unknown:
            known = ', '.join(sorted(self.values)) or 'none'
            raise ConfigError(unknown[0], f'unknown parameter (declared: {known})')


def flat_defaults(config, prefix=''):
    """Return ``{prefix + dotted_name: default}`` for a (nested) config dataclass."""
    return _flatten(as_dict(config), prefix, {})


def apply_values(config, values, prefix=''):
    """Return ``config`` with ``values`` (keys with ``prefix``) applied and validated."""
    return override(config, {name[len(prefix):]: value for name, value in values.items()
                             if name.startswith(prefix)}, prefix)
