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
Speed of the Katana experiment: steps per second per model, and the protocol's wall time.

Learning is measured on a babbling stream (every strategy that learns, together, as in
the experiment) beside the same loop without learners (babbling and kinematics only), and
the harness's own shared stream with COMBINED reading the AS and DSM beside it, against
the same stream with COMBINED learning them again.
Acting is measured with each strategy's (and the oracle's) own ``act`` (one arm, one
call per step) and with its batch policy over many snapshots (arm-steps per second),
the scalar rate being the baseline. The protocol rows run one seed of the default protocol (the
models, the NN reference and the oracle) under the paper's profile and the best one,
the paper's being the best's baseline; ``quick`` runs a reduced one.
"""

import time

from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.katana import KatanaArm
from katana_sm.core.oracle import Oracle
from katana_sm.core.reaching import (make_continuous_task, OracleBatch, run_continuous,
                                     run_continuous_batch)
from katana_sm.core.strategies import STRATEGIES
from katana_sm.experiments import katana
import numpy as np


def _babble(arm, config, steps, learners, seed=0):
    babbler = RandomBabbling(arm.space, np.random.default_rng(seed), config.babble)
    theta = arm.mid_posture()
    start = time.perf_counter()
    for _ in range(steps):
        x = arm.forward(theta)
        command = babbler.command(theta)
        for model in learners:
            model.learn(theta, command, x)
        theta = arm.step(theta, command)
    return steps / (time.perf_counter() - start)


def build_learner(s, arm, config):
    """Return strategy ``s``'s fresh model; one that draws (COMBINED's RL) gets a generator."""
    return s.build(arm.space, s.config_of(config),
                   np.random.default_rng(0) if s.generator else None)


def stream_rates(steps):
    """
    Return the harness's shared stream's steps per second: ``(shared, again)``.

    ``shared``: COMBINED reading the stream's AS and DSM (``CombinedStrategy.share``);
    ``again``: the same stream with COMBINED learning them again, the baseline.
    """
    config = katana.make_config({'steps': steps, 'tool.at_step': steps, 'eval.every': steps})
    names = katana._streams(config)['shared']
    rates = {}
    for label, share in (('again', lambda learners: None), ('shared', katana._share_parts)):
        real, katana._share_parts = katana._share_parts, share
        try:
            start = time.perf_counter()
            katana._babble_stream(config, 0, 'shared', names)
            rates[label] = steps / (time.perf_counter() - start)
        finally:
            katana._share_parts = real
    return names, rates['shared'], rates['again']


def run(quick=False):
    config = katana.make_config()
    arm = KatanaArm()
    steps = 3000 if quick else 21000
    rows = []
    bare = _babble(arm, config, 2000, [])
    learning = [s for s in STRATEGIES if s.learns]
    learned = {s.name: build_learner(s, arm, config) for s in learning}
    both = _babble(arm, config, steps, list(learned.values()))
    rows.append({'benchmark': f"katana learn ({' + '.join(learned)}, babbling)",
                 'case': f'{steps} steps, '
                 f"{' + '.join(str(m.n_neurons) for m in learned.values())} neurons",
                 'value': both, 'unit': 'steps/s', 'baseline': bare, 'target': None})
    for s in learning:
        fresh = build_learner(s, arm, config)
        rate = _babble(arm, config, min(steps, 3000), [fresh])
        rows.append({'benchmark': f'katana learn {s.name}', 'case': '3000 babbling steps',
                     'value': rate, 'unit': 'steps/s', 'baseline': bare, 'target': None})
    names, shared, again = stream_rates(steps)
    rows.append({'benchmark': f"katana babbling stream ({' + '.join(names)})",
                 'case': f'{steps} steps, COMBINED reading AS and DSM vs learning them again',
                 'value': shared, 'unit': 'steps/s', 'baseline': again, 'target': None})
    task = make_continuous_task(arm, np.random.default_rng(1), n_iterations=1000, n_stops=24)
    snapshots = 20
    oracle = Oracle(arm)
    policies, singles = {}, {}
    for s in STRATEGIES:
        if s.learns:
            model = learned[s.name]
            copies = [type(model).from_state_dict(model.state_dict())] * snapshots
        else:
            model = s.build(arm.space, s.config_of(config), np.random.default_rng(2))
            copies = [s.build(arm.space, s.config_of(config), np.random.default_rng(3 + i))
                      for i in range(snapshots)]
        policies[s.name], singles[s.name] = s.batch(copies), model
    policies['oracle'], singles['oracle'] = OracleBatch(oracle, snapshots), oracle
    for name in policies:
        start = time.perf_counter()
        run_continuous(singles[name], arm, task)
        scalar = task.n_iterations / (time.perf_counter() - start)
        start = time.perf_counter()
        run_continuous_batch(policies[name], arm, task)
        batched = snapshots * task.n_iterations / (time.perf_counter() - start)
        rows.append({'benchmark': f'katana act {name}', 'case': f'batch of {snapshots} '
                     'snapshots vs own act', 'value': batched, 'unit': 'arm-steps/s',
                     'baseline': scalar, 'target': None})
    overrides = {'steps': 8000, 'tool.at_step': 4000} if quick else {}
    walls = {}
    for profile in ('paper', 'best'):
        protocol = katana.make_config(overrides, profile=profile)
        start = time.perf_counter()
        # As `reproduce katana --seeds 1` runs it: the evaluations in a pool of workers.
        (result,) = katana.run_seeds(protocol, 1)
        walls[profile] = wall = time.perf_counter() - start
        rows.append({'benchmark': f'katana protocol, one seed, {profile} profile',
                     'case': f'{protocol.steps} babbling steps, {len(result["evaluations"])} '
                     f'evaluations ({protocol.eval.protocol}), {len(katana.MODELS)} models, '
                     f'evaluated by {protocol.workers} workers',
                     'value': wall, 'unit': 's',
                     'baseline': walls['paper'] if profile == 'best' else None,
                     'target': '<= 60' if not quick else None})
        rows.append({'benchmark': f'katana protocol, {profile} profile: babbling part',
                     'case': f'{protocol.steps} steps', 'value': result['babble_time_s'],
                     'unit': 's', 'baseline': None, 'target': None})
    return rows
