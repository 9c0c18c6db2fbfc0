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

Learning is measured on a babbling stream (AS and DSM learning together, as in the
experiment) beside the same loop without learners (babbling and kinematics only).
Acting is measured with each model's own ``act`` (one arm, one call per step) and
with its batch policy over many snapshots (arm-steps per second), the scalar rate
being the baseline. The protocol rows run one seed of the default protocol (the
models, the NN reference and the oracle) under the paper's profile and the best one,
the paper's being the best's baseline; ``quick`` runs a reduced one.
"""

import time

from katana_sm.core.absolute import AbsoluteStrategy
from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.dsm import DynamicSensoryMotor
from katana_sm.core.katana import KatanaArm
from katana_sm.core.oracle import Oracle
from katana_sm.core.reaching import (ASBatch, DSMBatch, make_continuous_task, OracleBatch,
                                     RLBatch, run_continuous, run_continuous_batch)
from katana_sm.core.reinforcement import ReinforcementStrategy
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


def run(quick=False):
    config = katana.make_config()
    arm = KatanaArm()
    steps = 3000 if quick else 21000
    rows = []
    bare = _babble(arm, config, 2000, [])
    as_model = AbsoluteStrategy(arm.space, config.as_)
    dsm = DynamicSensoryMotor(arm.space, config.dsm)
    both = _babble(arm, config, steps, [as_model, dsm])
    rows.append({'benchmark': 'katana learn (AS + DSM, babbling)', 'case': f'{steps} steps, '
                 f'{as_model.n_neurons} + {dsm.n_neurons} neurons', 'value': both,
                 'unit': 'steps/s', 'baseline': bare, 'target': None})
    for name, model in (('AS', as_model), ('DSM', dsm)):
        fresh = type(model)(arm.space, model.config)
        rate = _babble(arm, config, min(steps, 3000), [fresh])
        rows.append({'benchmark': f'katana learn {name}', 'case': '3000 babbling steps',
                     'value': rate, 'unit': 'steps/s', 'baseline': bare, 'target': None})
    task = make_continuous_task(arm, np.random.default_rng(1), n_iterations=1000, n_stops=24)
    snapshots = 20
    copies = {'AS': [AbsoluteStrategy.from_state_dict(as_model.state_dict())] * snapshots,
              'DSM': [DynamicSensoryMotor.from_state_dict(dsm.state_dict())] * snapshots}
    rl = ReinforcementStrategy(arm.space, config.rl, np.random.default_rng(2))
    oracle = Oracle(arm)
    policies = {'AS': ASBatch(copies['AS']), 'DSM': DSMBatch(copies['DSM']),
                'RL': RLBatch(arm.space, config.rl,
                              [np.random.default_rng(3 + i) for i in range(snapshots)]),
                'oracle': OracleBatch(oracle, snapshots)}
    singles = {'AS': as_model, 'DSM': dsm, 'RL': rl, 'oracle': oracle}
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
