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
Profiles: named sets of parameters that every entry point takes.

A profile is a ROS 2 params file under ``config/`` (``paper`` is the default: the
code's own defaults, the reproduction; ``best`` holds the extensions that make
the strategies reach). The node graph applies it as any params file; the
lock-step harness reads the same file and takes, from every node section, the
parameter groups it shares with the nodes (``dsm.*`` of ``/dsm/dsm_controller``,
``babble.*`` of ``/babbling``, ...). So one file sets a model the same way in the
graph and in the harness.

A harness group set to two different values by two sections is an error naming
both, since the harness has one value where the graph has one per node.
"""

import os

from katana_sm.core.config import ConfigError

#: Profile used when none is named: the code's defaults (the paper's reading).
DEFAULT_PROFILE = 'paper'


def profile_path(profile):
    """
    Return the params file of ``profile``: a name under ``config/`` or a path.

    :raises ConfigError: when there is no such profile.
    """
    from katana_sm.graphs import config_dir
    text = str(profile)
    if os.sep in text or text.endswith(('.yaml', '.yml')):
        path = text
    else:
        path = os.path.join(config_dir(), text + '.yaml')
    if not os.path.isfile(path):
        known = sorted(f[:-5] for f in os.listdir(config_dir()) if f.endswith('.yaml'))
        raise ConfigError('profile', f'no profile {text!r} ({path} does not exist; '
                          f"known: {', '.join(known)})")
    return path


def harness_overrides(profile, groups):
    """
    Return the dotted overrides a profile gives the lock-step harness.

    :param profile: a profile name or a params file path (None: no overrides).
    :param groups: the harness's parameter groups, e.g. ``('as', 'dsm', 'babble')``.
    :return: ``{dotted_name: value}``.
    :raises ConfigError: for a missing or malformed file, or a group member set to
        two values by two sections (naming both sections).
    """
    from katana_sm.ros.params import read_params_file

    if profile is None:
        return {}
    path = profile_path(profile)
    out, source = {}, {}
    for section, values in read_params_file(path).items():
        for name, value in values.items():
            if name.split('.')[0] not in groups:
                continue
            if name in out and out[name] != value:
                raise ConfigError(name, f'{path} sets it to {out[name]!r} in {source[name]} '
                                  f'and to {value!r} in {section}; the harness has one value')
            out[name], source[name] = value, section
    return out
