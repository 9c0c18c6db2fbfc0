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

"""Action selection: the single-arm plain-Python path chooses as the batched one."""

from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.katana import KatanaArm
from katana_sm.core.selection import choose_commands, choose_one_jointwise
import numpy as np


def test_single_arm_choice_is_the_batched_choice_bit_for_bit():
    rng = np.random.default_rng(0)
    for _ in range(3000):
        n, m = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        scale = 10.0 ** rng.uniform(-4, 0)
        moves = rng.normal(0.0, scale, (n, m))
        # Some joints predict nothing, some exactly opposite moves tie.
        moves[rng.random(n) < 0.2] = 0.0
        x_hand, x_target = rng.normal(size=m), rng.normal(size=m)
        if rng.random() < 0.1:
            x_target = x_hand.copy()
        batched = choose_commands(moves[None], x_hand[None], x_target[None])[0]
        assert choose_one_jointwise(moves.tolist(), x_hand, x_target) == batched.tolist()


def test_a_dsm_takes_the_same_decision_on_either_path():
    arm = KatanaArm()
    rng = np.random.default_rng(1)
    model = DynamicSensoryMotor(arm.space, DSMConfig())
    theta = arm.mid_posture()
    for _ in range(3000):
        command = rng.integers(-1, 2, arm.n_joints).astype(float)
        model.learn(theta, command, arm.forward(theta))
        theta = arm.step(theta, command)
    for _ in range(200):
        theta = arm.clamp(arm.mid_posture() + rng.uniform(-0.6, 0.6, arm.n_joints))
        goal = arm.clamp(arm.mid_posture() + rng.uniform(-0.6, 0.6, arm.n_joints))
        x_hand, x_target = arm.forward(theta), arm.forward(goal)
        laws, _ = model._winner_laws(arm.space.normalise_joints(theta))
        batched = choose_commands((laws * arm.space.sensor_scale)[None], x_hand[None],
                                  x_target[None])[0]
        assert model.act(theta, x_hand, x_target).tolist() == batched.tolist()
