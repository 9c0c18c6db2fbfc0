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
Typed configuration: dataclasses with validation and dotted-name overrides.

Every model and experiment parameter lives in a frozen dataclass whose defaults
are the reference values. ``override(config, {'dsm.vigilance': '0.05'})``
returns a new configuration; an unknown name or a value of the wrong type or out
of range raises :class:`ConfigError` naming the key.
"""

import dataclasses
import keyword
import math
import typing


class ConfigError(ValueError):
    """A configuration key is unknown or its value is invalid; ``key`` names it."""

    def __init__(self, key, message):
        super().__init__(f"parameter '{key}': {message}")
        self.key = key
        self.message = message


def check(key, ok, message):
    """Raise :class:`ConfigError` for ``key`` unless ``ok``."""
    if not ok:
        raise ConfigError(key, message)


def check_range(key, value, low=-math.inf, high=math.inf, low_open=False, high_open=False):
    """Check ``low <= value <= high`` (strict where ``*_open``) and that it is finite."""
    check(key, isinstance(value, (int, float)) and not isinstance(value, bool),
          f'expected a number, got {value!r}')
    check(key, math.isfinite(value), f'must be finite, got {value!r}')
    lo_ok = value > low if low_open else value >= low
    hi_ok = value < high if high_open else value <= high
    lo_b = '(' if low_open else '['
    hi_b = ')' if high_open else ']'
    check(key, lo_ok and hi_ok, f'must be in {lo_b}{low}, {high}{hi_b}, got {value!r}')


def check_choice(key, value, choices):
    """Check ``value`` is one of ``choices``."""
    check(key, value in choices, f'must be one of {sorted(choices)}, got {value!r}')


def _coerce(key, text, kind):
    """Convert ``text`` (a string from a command line, or a YAML value) to ``kind``."""
    origin = typing.get_origin(kind)
    if origin is typing.Union:
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if text is None or (isinstance(text, str) and text.lower() in ('none', 'null')):
            return None
        return _coerce(key, text, args[0])
    if origin in (tuple, list):
        (inner, *_) = typing.get_args(kind) or (float,)
        if isinstance(text, str):
            parts = [p for p in text.strip('[]() ').split(',') if p.strip()]
        elif isinstance(text, (list, tuple)):
            parts = list(text)
        else:
            raise ConfigError(key, f'expected a list, got {text!r}')
        return tuple(_coerce(key, p.strip() if isinstance(p, str) else p, inner) for p in parts)
    if kind is bool:
        if isinstance(text, bool):
            return text
        if isinstance(text, str) and text.lower() in ('true', '1', 'yes', 'on'):
            return True
        if isinstance(text, str) and text.lower() in ('false', '0', 'no', 'off'):
            return False
        raise ConfigError(key, f'expected true or false, got {text!r}')
    if kind is int:
        if isinstance(text, bool):
            raise ConfigError(key, f'expected an integer, got {text!r}')
        if isinstance(text, int):
            return text
        try:
            as_float = float(text)
        except (TypeError, ValueError):
            raise ConfigError(key, f'expected an integer, got {text!r}') from None
        if not as_float.is_integer():
            raise ConfigError(key, f'expected an integer, got {text!r}')
        return int(as_float)
    if kind is float:
        if isinstance(text, bool):
            raise ConfigError(key, f'expected a number, got {text!r}')
        try:
            return float(text)
        except (TypeError, ValueError):
            raise ConfigError(key, f'expected a number, got {text!r}') from None
    if kind is str:
        if not isinstance(text, (str, int, float)) or isinstance(text, bool):
            raise ConfigError(key, f'expected a string, got {text!r}')
        return str(text)
    raise ConfigError(key, f'unsupported parameter type {kind!r}')


def _attribute(name):
    """Map a public parameter name to its attribute (``as`` is stored as ``as_``)."""
    return name + '_' if keyword.iskeyword(name) else name


def _public(attr):
    """Map an attribute name to its public parameter name."""
    return attr[:-1] if attr.endswith('_') and keyword.iskeyword(attr[:-1]) else attr


def _field_types(config):
    return typing.get_type_hints(type(config))


def override(config, values, prefix=''):
    """
    Return a copy of ``config`` with dotted-name ``values`` applied.

    :param config: a dataclass instance, possibly holding nested dataclasses.
    :param values: mapping of dotted names (``'dsm.vigilance'``) or nested mappings
        to values (strings are parsed according to the field's type).
    :param prefix: name of ``config`` itself, used in error messages.
    :return: a new, validated configuration.
    :raises ConfigError: for an unknown name or an invalid value.
    """
    nested = {}
    for name, value in values.items():
        head, _, rest = str(name).partition('.')
        if rest or isinstance(value, dict):
            group = nested.setdefault(head, {})
            if not isinstance(group, dict):
                raise ConfigError(prefix + head, 'set both as a value and as a group')
            group.update({rest: value} if rest else value)
        else:
            if isinstance(nested.get(head), dict):
                raise ConfigError(prefix + head, 'set both as a value and as a group')
            nested[head] = value
    types = _field_types(config)
    changes = {}
    for head, value in nested.items():
        key = prefix + head
        attr = _attribute(head)
        if attr not in types:
            known = ', '.join(sorted(prefix + _public(t) for t in types))
            raise ConfigError(key, f'unknown parameter (known here: {known})')
        current = getattr(config, attr)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(key, 'is a group of parameters; set one of its members')
            changes[attr] = override(current, value, prefix=key + '.')
        else:
            if isinstance(value, dict):
                raise ConfigError(key, 'is a value, not a group of parameters')
            changes[attr] = _coerce(key, value, types[attr])
    if not changes:
        return config
    try:
        # The dataclass validates itself in __post_init__, naming its own fields.
        return dataclasses.replace(config, **changes)
    except ConfigError as err:
        raise ConfigError(prefix + err.key, err.message) from None


def parse_assignments(pairs):
    """
    Parse ``['a.b=1', 'c=x']`` into ``{'a.b': '1', 'c': 'x'}``.

    :raises ConfigError: for an item without ``=``.
    """
    out = {}
    for pair in pairs or ():
        name, sep, value = pair.partition('=')
        if not sep or not name.strip():
            raise ConfigError(pair, "expected key=value, e.g. 'dsm.vigilance=0.05'")
        out[name.strip()] = value.strip()
    return out


def as_dict(config):
    """Return ``config`` as plain nested dicts (tuples become lists), for JSON."""
    return {_public(f.name): (as_dict(getattr(config, f.name))
                              if dataclasses.is_dataclass(getattr(config, f.name))
                              else as_dict_value(getattr(config, f.name)))
            for f in dataclasses.fields(config)}


def config_differences(declared, stored, prefix=''):
    """
    Return where two configurations of one dataclass differ.

    :param prefix: put before every name, e.g. ``'dsm.'``.
    :return: ``[(dotted name, declared value, stored value)]``, in declaration order.
    """
    out = []
    for field in dataclasses.fields(declared):
        mine, theirs = getattr(declared, field.name), getattr(stored, field.name)
        name = prefix + _public(field.name)
        if dataclasses.is_dataclass(mine):
            out.extend(config_differences(mine, theirs, name + '.'))
        elif as_dict_value(mine) != as_dict_value(theirs):
            out.append((name, mine, theirs))
    return out


def as_dict_value(value):
    """Return a field's value as :func:`as_dict` stores it (tuples become lists)."""
    if isinstance(value, tuple):
        return [as_dict_value(v) for v in value]
    return value


def flat_names(config, prefix=''):
    """Return every dotted parameter name of ``config``, in declaration order."""
    names = []
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            names.extend(flat_names(value, prefix + _public(field.name) + '.'))
        else:
            names.append(prefix + _public(field.name))
    return names
