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

"""The oracle: the body's own Jacobian, with and without the tool."""

from katana_sm.core.katana import DEFAULT_TOOL_LENGTH_M, KatanaArm
from katana_sm.core.metrics import error_stats
from katana_sm.core.oracle import Oracle, OracleConfig
from katana_sm.core.reaching import make_static_task, OracleBatch, run_static_batch
import numpy as np
import pytest


@pytest.fixture(scope='module')
def arm():
    return KatanaArm()


#: What two runs of the same commands may differ by, in metres (a picometre): a matrix
#: product over a batch sums in another order than over one arm, and which order a CPU's
#: BLAS kernel takes differs from machine to machine, so a distance that should be 0 is
#: 0 on one and 1e-16 on another. A relative tolerance alone cannot hold a 0.
SAME_M = 1e-12


def test_oracle_with_every_command_reaches_static_targets_within_millimetres(arm):
    task = make_static_task(arm, np.random.default_rng(7), n_targets=100)
    oracle = Oracle(arm, OracleConfig(select='exhaustive'))
    errors = run_static_batch(OracleBatch(oracle, task.n_targets), arm, task)
    stats = error_stats(errors)
    assert stats['within'] >= 0.85 and stats['median'] < 0.003


def test_oracle_follows_its_body_when_the_tool_is_added(arm):
    tool = arm.with_tool(DEFAULT_TOOL_LENGTH_M)
    oracle = Oracle(arm)
    theta = arm.mid_posture()
    np.testing.assert_allclose(oracle.moves(theta), arm.jacobian(theta).T * 0.01,
                               atol=SAME_M)
    oracle.body = tool
    np.testing.assert_allclose(oracle.moves(theta), tool.jacobian(theta).T * 0.01,
                               atol=SAME_M)
