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

"""The interface's logger throttles per call site, and per key within one."""

from katana_sm.ros.interface import Logger


def _logger():
    lines = []
    return Logger(lambda level, text: lines.append((level, text))), lines


def test_one_call_site_is_throttled():
    logger, lines = _logger()
    for i in range(5):
        logger.warning(f'bad {i}', throttle_duration_sec=60.0)
    assert lines == [('warning', 'bad 0')]


def test_a_throttle_key_keeps_one_input_from_silencing_another():
    logger, lines = _logger()
    for what in ('joint_states', 'hand_position', 'joint_states', 'hand_position'):
        logger.warning(f'dropped {what}', throttle_duration_sec=60.0, throttle_key=what)
    assert lines == [('warning', 'dropped joint_states'), ('warning', 'dropped hand_position')]


def test_once_and_unthrottled_messages():
    logger, lines = _logger()
    for _ in range(3):
        logger.info('first only', once=True)
        logger.error('every time')
    assert lines == [('info', 'first only'), ('error', 'every time')] + \
        [('error', 'every time')] * 2
