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

"""The benchmarks' own set-ups still build what they measure (no timing here)."""

from benchmarks import bench_katana, bench_latency
from katana_sm.core.katana import KatanaArm
from katana_sm.core.strategies import STRATEGIES
from katana_sm.experiments import katana
import numpy as np


def test_the_latency_benchmarks_model_loads_and_reaches_along_its_walk():
    model, walk = bench_latency.build_model(neurons_per_layer=300)
    assert model.neurons_per_layer == [300] * 4
    arm = KatanaArm()
    theta = walk[0]
    command = model.act(theta, arm.forward(theta), arm.forward(walk[40]))
    assert np.any(command != 0.0)


def test_the_katana_benchmark_builds_every_learner_and_times_both_streams():
    config, arm = katana.make_config(), KatanaArm()
    learners = [bench_katana.build_learner(s, arm, config) for s in STRATEGIES if s.learns]
    assert bench_katana._babble(arm, config, 30, learners) > 0
    assert all(model.n_neurons > 0 for model in learners)
    names, shared, again = bench_katana.stream_rates(30)
    assert {'AS', 'DSM', 'COMBINED'} <= set(names) and shared > 0 and again > 0
