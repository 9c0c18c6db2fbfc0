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

"""The reaching metrics: error statistics, spread over seeds, recovery."""

from katana_sm.core.metrics import error_stats, mean_spread, recovery_steps
import numpy as np
import pytest


def test_error_statistics_and_spread_over_seeds():
    stats = error_stats([0.001, 0.002, 0.004, 0.010], within=0.005)
    assert stats['mean'] == pytest.approx(0.00425)
    assert stats['median'] == pytest.approx(0.003)
    assert stats['within'] == 0.75
    assert stats['p90'] == pytest.approx(np.percentile([0.001, 0.002, 0.004, 0.010], 90))
    # Lost: strictly beyond the threshold (50 mm by default).
    assert stats['lost'] == 0.0
    assert error_stats([0.001, 0.05, 0.0500001, 0.3])['lost'] == 0.5
    assert error_stats([0.001, 0.02, 0.03, 0.3], lost=0.025)['lost'] == 0.5
    assert mean_spread([1.0, 3.0]) == {'mean': 2.0, 'spread': pytest.approx(2 ** 0.5),
                                       'count': 2}
    assert mean_spread([None, 4.0]) == {'mean': 4.0, 'spread': 0.0, 'count': 1}
    assert mean_spread([None]) == {'mean': None, 'spread': None, 'count': 0}


def test_recovery_counts_babbling_steps_until_within_the_factor():
    steps = [100, 200, 300, 400]
    assert recovery_steps(steps, [9.0, 4.0, 2.0, 1.0], 100, 2.0, 1.5) == 200
    assert recovery_steps(steps, [2.5, 4.0, 2.0, 1.0], 100, 2.0, 1.5) == 0
    assert recovery_steps(steps, [9.0, 9.0, 9.0, 9.0], 100, 2.0, 1.5) is None
