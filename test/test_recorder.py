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

"""The stop recorder pairs targets with hands by stamp, whatever the arrival order."""

from katana_sm.core.recorder import StopRecorder
import pytest


def test_errors_are_measured_at_the_stop_stamps_in_any_arrival_order():
    rec = StopRecorder(['AS', 'DSM'])
    rec.neurons('AS', 12)
    rec.start(1000, False)
    rec.hand('AS', 10, [0.0, 0.0, 0.0])
    rec.stop(10, [0.0, 0.0, 0.1])          # AS's hand is here, DSM's comes later
    rec.hand('DSM', 10, [0.0, 0.0, 0.05])
    rec.stop(20, [1.0, 0.0, 0.0])
    rec.hand('DSM', 20, [1.0, 0.0, 0.0])
    rec.hand('AS', 20, [0.0, 0.0, 0.0])
    rows = {r['model']: r for r in rec.end()}
    assert rows['AS']['errors_m'] == pytest.approx([0.1, 1.0])
    assert rows['DSM']['errors_m'] == pytest.approx([0.05, 0.0])
    assert rows['AS']['mean_m'] == pytest.approx(0.55)
    assert rows['AS']['neurons'] == 12 and rows['AS']['step'] == 1000
    assert rows['DSM']['missing'] == 0


def test_a_stop_whose_hand_never_came_is_counted_missing():
    rec = StopRecorder(['RL'])
    rec.start(0, True)
    rec.stop(5, [0.0, 0.0, 0.0])
    row = rec.end()[0]
    assert row['missing'] == 1 and row['mean_m'] is None and row['tool'] is True


def test_stops_outside_an_evaluation_are_ignored():
    rec = StopRecorder(['AS'])
    rec.stop(5, [0.0, 0.0, 0.0])
    assert rec.end() == []


def test_an_arm_already_measured_is_not_measured_again_while_another_lags():
    rec = StopRecorder(['a', 'b'])
    rec.start(0, False)
    rec.hand('a', 1, [1.0, 0.0, 0.0])
    rec.stop(1, [0.0, 0.0, 0.0])
    rec.hand('a', 2, [2.0, 0.0, 0.0])
    rec.stop(2, [0.0, 0.0, 0.0])
    rec.hand('b', 1, [0.0, 3.0, 0.0])
    rec.hand('b', 2, [0.0, 4.0, 0.0])
    rows = {r['model']: r['errors_m'] for r in rec.end()}
    assert rows == {'a': [1.0, 2.0], 'b': [3.0, 4.0]}
