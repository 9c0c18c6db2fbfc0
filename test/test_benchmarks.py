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

from benchmarks import bench_latency
from katana_sm.core.katana import KatanaArm
import numpy as np


def test_the_latency_benchmarks_model_loads_and_reaches_along_its_walk():
    model, walk = bench_latency.build_model(neurons_per_layer=300)
    assert model.neurons_per_layer == [300] * 4
    arm = KatanaArm()
    theta = walk[0]
    command = model.act(theta, arm.forward(theta), arm.forward(walk[40]))
    assert np.any(command != 0.0)
