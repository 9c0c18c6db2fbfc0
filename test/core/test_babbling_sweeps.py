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

"""Goal babbling's joint-space sweeps: off by default, the share held, coverage, seeded."""

from katana_sm.core.babbling import BabblingConfig, GoalBabbling, RandomBabbling
from katana_sm.core.body import step_toward
from katana_sm.core.config import ConfigError, override
from katana_sm.core.katana import JOINT_HIGH, JOINT_LOW, KatanaArm
import numpy as np
import pytest


class _Seeker:
    """A policy that steps each joint straight toward a posture of the goal's hand."""

    def __init__(self, arm):
        self.arm = arm

    def __call__(self, theta, x_hand, x_target):
        goal, ok = self.arm.inverse(x_target, near=theta, n_orientations=60)
        return step_toward(goal if ok else theta, theta, self.arm.space.step)


def _goal_config(**kw):
    values = {'mode': 'goal', 'goal_every': 150, 'goal_noise': 0.3, 'goal_home': True,
              'goal_tolerance_m': 0.003}
    values.update(kw)
    return BabblingConfig(**values)


def _run(config, steps, seed=3):
    arm = KatanaArm()
    babbler = GoalBabbling(arm, np.random.default_rng(seed), config, _Seeker(arm))
    theta = arm.mid_posture()
    thetas, commands, swept = [], [], []
    for _ in range(steps):
        before = babbler.swept_steps
        command = babbler.command(theta)
        thetas.append(theta)
        commands.append(command)
        # Which sweep the step belongs to (0: none).
        swept.append(babbler.sweeps if babbler.swept_steps > before else 0)
        theta = arm.step(theta, command)
    babbler.swept = np.array(swept)
    return np.array(thetas), np.array(commands), babbler


def _normalised(thetas):
    return (thetas - np.array(JOINT_LOW)) / (np.array(JOINT_HIGH) - np.array(JOINT_LOW))


def test_without_a_share_nothing_changes_whatever_the_other_sweep_parameters():
    _, plain, b = _run(_goal_config(), 1500)
    _, other, b2 = _run(_goal_config(sweep_walk=7, sweep_steps_max=11), 1500)
    np.testing.assert_array_equal(plain, other)
    assert b.sweeps == b2.sweeps == 0 and b.swept_steps == 0


@pytest.mark.parametrize('share', [0.25, 0.6])
def test_the_share_of_steps_swept_is_held(share):
    steps = 4000
    _, _, babbler = _run(_goal_config(sweep_share=share, sweep_walk=200), steps)
    assert babbler.sweeps >= 3 and babbler.steps == steps
    # Held to within one sweep (at most sweep_steps_max steps) of the share.
    assert abs(babbler.swept_steps - share * steps) <= 400
    assert babbler.goals >= 3  # goals still take the rest


def test_a_sweep_moves_the_joints_together_straight_to_its_posture():
    config = _goal_config(sweep_share=0.5, sweep_walk=300, sweep_noise=0.0)
    thetas, commands, babbler = _run(config, 1200)
    swept = babbler.swept
    assert swept.any() and not swept.all()
    moves = commands[swept == 1]  # the first sweep
    assert len(moves) >= 20
    signs = np.sign(moves[np.abs(moves).max(axis=1) > 0.99])
    for joint in range(moves.shape[1]):
        nonzero = signs[:, joint][signs[:, joint] != 0]
        assert len(set(nonzero)) <= 1, f'joint {joint} turned back within a sweep'
    # At least two joints move at once for most of the sweep.
    assert np.mean((np.abs(moves) > 0.5).sum(axis=1) >= 2) > 0.5


def test_sweeps_reach_postures_of_a_long_random_walk_that_goals_from_home_do_not():
    arm = KatanaArm()
    # Stand-ins for the task: long random walks of the joints from the rest posture,
    # each its own (none is the sweeps' private walk).
    walks = []
    for seed in (99, 100, 101):
        walker = RandomBabbling(arm.space, np.random.default_rng(seed), BabblingConfig())
        theta, walk = arm.mid_posture(), []
        for _ in range(12000):
            theta = arm.step(theta, walker.command(theta))
            walk.append(theta)
        walks.append(_normalised(np.array(walk))[::40])

    def covered(config):
        # The share of the walks' postures within 0.3 (normalised L1) of one visited.
        thetas, _, _ = _run(config, 8000, seed=4)
        visited = _normalised(thetas)[::5]
        return np.mean([np.mean(np.abs(w[:, None, :] - visited[None, :, :]).sum(axis=2)
                                .min(axis=1) <= 0.3) for w in walks])
    home_only = covered(_goal_config())
    with_sweeps = covered(_goal_config(sweep_share=0.5))
    # Measured: 0.19 from home, 0.31 with sweeps (random babbling: 0.47).
    assert with_sweeps >= home_only + 0.06, (home_only, with_sweeps)


def test_sweeps_are_seeded():
    config = _goal_config(sweep_share=0.5)
    _, a, _ = _run(config, 1500, seed=5)
    _, b, _ = _run(config, 1500, seed=5)
    _, c, _ = _run(config, 1500, seed=6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize('key, value', [('sweep_share', 1.5), ('sweep_share', -0.1),
                                        ('sweep_walk', 0), ('sweep_steps_max', 0),
                                        ('sweep_noise', 1.2),
                                        ('sweep_walk', 2.5)])
def test_bad_sweep_parameters_name_the_parameter(key, value):
    with pytest.raises(ConfigError, match=key):
        override(BabblingConfig(), {key: value})
