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
Scale of the core: winner search, recruitment and DSM decision vs neurons per layer.

Each size is measured beside a naive numpy full scan of the same prototypes
(``argmin(|W - e|.sum(1))``), the baseline the issue names (~5.6 ms at 10^5).
Prototypes are 4-dimensional, recruited along a random walk (as babbling does),
and queries are postures near the walk (0.01 off it per dimension), or far from
it (0.2 off).
"""

import time
import tracemalloc

from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.saw import SAW
from katana_sm.core.space import SensorimotorSpace
import numpy as np


def _walk(rng, n, dims=4, step=0.01):
    steps = rng.integers(-1, 2, (n, dims)) * step
    return np.mod(np.cumsum(steps, axis=0) + 0.5, 1.0)


def _time_per_call(fn, args, min_time=0.2):
    fn(args[0])
    count, start = 0, time.perf_counter()
    while True:
        for a in args:
            fn(a)
        count += len(args)
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return elapsed / count


def run(quick=False):
    rng = np.random.default_rng(0)
    sizes = [10 ** 2, 10 ** 3, 10 ** 4] if quick else [10 ** 2, 10 ** 3, 10 ** 4, 10 ** 5]
    rows = []
    for n in sizes:
        points = _walk(rng, n) + rng.normal(0.0, 0.002, (n, 4))
        saw = SAW(4)
        start = time.perf_counter()
        recruit_s = 0.0
        for p in points:
            # as in learning: search the winner, then recruit (which regrids the
            # index when the layer has doubled: timed with the recruitment)
            saw.winner(p)
            t0 = time.perf_counter()
            saw.recruit(p)
            recruit_s += time.perf_counter() - t0
        step_s = (time.perf_counter() - start) / n
        recruit_s /= n
        queries = points[rng.integers(0, n, 200)] + rng.normal(0.0, 0.01, (200, 4))
        # Memory in a separate pass: tracemalloc slows every allocation down.
        tracemalloc.start()
        probe = SAW(4)
        for p in points:
            probe.recruit(p)
        probe.winner(points[0])
        current, _ = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        del probe
        protos = saw.prototypes.copy()
        search = _time_per_call(saw.winner, queries)
        # Inputs far from every prototype (0.2 off the walk per dimension): the slow case.
        far = points[rng.integers(0, n, 200)] + rng.normal(0.0, 0.2, (200, 4))
        search_far = _time_per_call(saw.winner, far)
        naive = _time_per_call(lambda e: int(np.argmin(np.abs(protos - e).sum(axis=1))),
                               queries[:20])
        rows += [
            {'benchmark': 'winner search', 'case': f'{n} neurons, 4-D', 'value': search * 1e3,
             'unit': 'ms', 'baseline': naive * 1e3, 'target': '<= 0.2 at 1e5'},
            {'benchmark': 'winner search, input far from the walk', 'case': f'{n} neurons, 4-D',
             'value': search_far * 1e3, 'unit': 'ms', 'baseline': naive * 1e3, 'target': None},
            {'benchmark': 'recruitment incl. regrids (amortised)',
             'case': f'{n} neurons', 'value': recruit_s * 1e6, 'unit': 'us/neuron',
             'baseline': None, 'target': 'O(1)'},
            {'benchmark': 'learning step: search + recruit', 'case': f'{n} neurons',
             'value': step_s * 1e6, 'unit': 'us', 'baseline': None, 'target': None},
            {'benchmark': 'memory held (prototypes + index)', 'case': f'{n} neurons',
             'value': current / n, 'unit': 'B/neuron', 'baseline': 4 * 8, 'target': 'O(n)'},
        ]
        # DSM decision: 4 layers of n neurons each, 3-D sensor.
        space = SensorimotorSpace((0.0,) * 4, (1.0,) * 4, (0.0,) * 3, (1.0,) * 3, 0.01)
        dsm = DynamicSensoryMotor(space, DSMConfig())
        for i, layer in enumerate(dsm.layers):
            layer.load(points)
            dsm._laws[i].load(rng.normal(0.0, 0.01, (n, 3)))
        states = [(q, rng.random(3), rng.random(3)) for q in queries[:50]]
        decide = _time_per_call(lambda s: dsm.act(*s), states)

        def naive_decide(s, protos=protos, laws=dsm._laws):
            theta, x, target = s
            j = np.stack([laws[i].array[int(np.argmin(np.abs(protos - theta).sum(axis=1)))]
                          for i in range(4)])
            cand = np.array([0.0, -1.0, 1.0])
            pred = x + cand[None, :, None] * j[:, None, :]
            return cand[np.argmax(-np.linalg.norm(pred - target, axis=-1), axis=1)]

        naive_d = _time_per_call(naive_decide, states[:10])
        rows.append({'benchmark': 'DSM decision (4 layers)', 'case': f'{n} neurons/layer',
                     'value': decide * 1e3, 'unit': 'ms', 'baseline': naive_d * 1e3,
                     'target': None})
    return rows
