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

"""The ROS command line and topic names resolve as rcl resolves them."""

from katana_sm.ros import names
import pytest


def test_ros_args_give_namespace_name_remaps_params_and_files():
    parsed = names.parse_ros_args([
        'prog', 'user_arg', '--ros-args', '-r', '__ns:=/dsm', '-r', '__node:=ctrl',
        '-r', 'joint_states:=/arm/joint_states', '-p', 'dsm.vigilance:=0.05',
        '-p', 'joints:=[a, b]', '--params-file', 'a.yaml', '--log-level', 'debug', '--',
        'tail', '--ros-args', '--param', 'other:x:=true'])
    assert parsed.namespace == '/dsm'
    assert parsed.node_name == 'ctrl'
    assert parsed.remaps == [(None, 'joint_states', '/arm/joint_states')]
    assert parsed.params == [(None, 'dsm.vigilance', 0.05), (None, 'joints', ['a', 'b']),
                             ('other', 'x', True)]
    assert parsed.params_files == ['a.yaml']
    assert parsed.log_level == 'debug'
    assert parsed.other_args == ['prog', 'user_arg', 'tail']


@pytest.mark.parametrize('argv,fragment', [
    (['--ros-args', '--bogus'], '--bogus'),
    (['--ros-args', '-r'], 'missing'),
    (['--ros-args', '-r', 'no_separator'], 'no_separator'),
    (['--ros-args', '-r', '__ns:=relative'], 'absolute'),
    (['--ros-args', '-r', '__node:=9lives'], '9lives'),
])
def test_bad_ros_args_are_errors_naming_the_item(argv, fragment):
    with pytest.raises(names.RosArgsError, match=fragment):
        names.parse_ros_args(argv)


@pytest.mark.parametrize('name,expected', [
    ('joint_states', '/dsm/joint_states'),
    ('/target_position', '/target_position'),
    ('forward_velocity_controller/commands', '/dsm/forward_velocity_controller/commands'),
    ('~/checkpoint', '/dsm/ctrl/checkpoint'),
    ('~', '/dsm/ctrl'),
    ('{node}/out', '/dsm/ctrl/out'),
])
def test_topic_names_expand_like_rcl(name, expected):
    assert names.expand_topic_name(name, '/dsm', 'ctrl') == expected


def test_relative_names_in_the_root_namespace_have_one_slash():
    assert names.expand_topic_name('joint_states', '/', 'sim') == '/joint_states'


def test_remaps_apply_to_the_expanded_name_and_respect_node_targets():
    rules = [('other', 'commands', '/x'), (None, 'commands', 'arm/commands')]
    assert names.resolve_topic_name('commands', '/dsm', 'ctrl', rules) == '/dsm/arm/commands'
    assert names.resolve_topic_name('/dsm/commands', '/dsm', 'ctrl', rules) == (
        '/dsm/arm/commands')
    assert names.resolve_topic_name('commands', '/dsm', 'other', rules) == '/x'
    assert names.resolve_topic_name('status', '/dsm', 'ctrl', rules) == '/dsm/status'


@pytest.mark.parametrize('bad', ['', 'a//b', 'trailing/', '1st', 'sp ace'])
def test_invalid_topic_names_are_errors(bad):
    with pytest.raises(names.RosArgsError):
        names.expand_topic_name(bad, '/', 'n')


def test_dds_topic_is_rt_prefixed():
    assert names.dds_topic_name('/dsm/joint_states') == 'rt/dsm/joint_states'
