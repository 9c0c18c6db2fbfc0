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

"""Motor babbling: limits, holds, what the learners see at a limit, goals, determinism."""

from katana_sm.core.babbling import (BabblingConfig, exploration_generator, GoalBabbling,
                                     RandomBabbling)
from katana_sm.core.body import step_toward
from katana_sm.core.config import ConfigError, override
from katana_sm.core.katana import JOINT_HIGH, JOINT_LOW, KatanaArm
from katana_sm.core.space import SensorimotorSpace
import numpy as np
import pytest


def babble(config, steps=20000, seed=0, arm=None):
    arm = arm or KatanaArm()
    babbler = RandomBabbling(arm.space, np.random.default_rng(seed), config)
    theta = arm.mid_posture()
    thetas, commands = [], []
    for _ in range(steps):
        command = babbler.command(theta)
        thetas.append(theta)
        commands.append(command)
        theta = arm.step(theta, command)
    return np.array(thetas), np.array(commands), babbler


@pytest.mark.parametrize('limit', ['push', 'turn'])
def test_babbling_never_leaves_joint_limits(limit):
    thetas, commands, _ = babble(BabblingConfig(limit=limit))
    assert np.all(thetas >= JOINT_LOW) and np.all(thetas <= JOINT_HIGH)
    # Every joint sweeps most of its range in 20000 steps.
    span = (thetas.max(axis=0) - thetas.min(axis=0)) / (np.array(JOINT_HIGH) - JOINT_LOW)
    assert np.all(span > 0.9)


def test_turn_babbling_never_commands_a_step_past_a_limit():
    thetas, commands, babbler = babble(BabblingConfig(limit='turn'), steps=8000)
    unclamped = thetas + 0.01 * commands
    assert np.all(unclamped >= np.array(JOINT_LOW) - 1e-12)
    assert np.all(unclamped <= np.array(JOINT_HIGH) + 1e-12)
    assert babbler.blocked_steps == 0 and babbler.bounces > 0


@pytest.mark.parametrize('dwell', [1, 3])
def test_push_babbling_shows_blocked_joints_for_dwell_steps_then_bounces(dwell):
    thetas, commands, babbler = babble(BabblingConfig(limit='push', dwell=dwell), steps=8000)
    at_high = thetas >= np.array(JOINT_HIGH) - 1e-12
    at_low = thetas <= np.array(JOINT_LOW) + 1e-12
    blocked = ((commands > 0) & at_high) | ((commands < 0) & at_low)
    assert blocked.sum() == babbler.blocked_steps > 0
    # A joint pushes into a limit for at most ``dwell`` consecutive steps.
    for j in range(4):
        run = 0
        for b in blocked[:, j]:
            run = run + 1 if b else 0
            assert run <= dwell
    # Pushing leaves the joint where it is: the learners see a command and no motion.
    moved = np.diff(thetas, axis=0)
    assert np.all(moved[blocked[:-1]] == 0.0)


def test_commands_are_held_for_the_drawn_number_of_steps():
    # A space with limits far away: no bounce interrupts a hold.
    space = SensorimotorSpace((-1e6,) * 3, (1e6,) * 3, (0.0,), (1.0,), 0.01)
    babbler = RandomBabbling(space, np.random.default_rng(3),
                             BabblingConfig(hold_min=5, hold_max=5))
    theta = np.zeros(3)
    commands = np.array([babbler.command(theta) for _ in range(600)])
    changes = np.flatnonzero(np.any(np.diff(commands, axis=0) != 0, axis=1)) + 1
    assert len(changes) > 50 and np.all(changes % 5 == 0)
    values, counts = np.unique(commands, return_counts=True)
    assert values.tolist() == [-1.0, 0.0, 1.0]
    assert np.all(counts > 0.25 * commands.size)


def test_same_seed_gives_the_same_babbling_and_another_seed_does_not():
    a = babble(BabblingConfig(), steps=3000, seed=7)[1]
    b = babble(BabblingConfig(), steps=3000, seed=7)[1]
    c = babble(BabblingConfig(), steps=3000, seed=8)[1]
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_bad_babbling_parameters_name_the_parameter():
    with pytest.raises(ConfigError, match='hold_max'):
        BabblingConfig(hold_min=10, hold_max=5)
    with pytest.raises(ConfigError, match='limit'):
        override(BabblingConfig(), {'limit': 'wrap'})
    with pytest.raises(TypeError, match='Generator'):
        RandomBabbling(KatanaArm().space, 0)


class _Seeker:
    """A policy that steps each joint straight toward a posture of the goal's hand."""

    def __init__(self, arm):
        self.arm = arm

    def __call__(self, theta, x_hand, x_target):
        goal, ok = self.arm.inverse(x_target, near=theta, n_orientations=90)
        return step_toward(goal if ok else theta, theta, self.arm.space.step)


def test_goal_babbling_goes_home_between_goals_and_ends_a_goal_once_reached():
    arm = KatanaArm()
    config = BabblingConfig(mode='goal', goal_every=400, goal_noise=0.0, goal_home=True,
                            goal_tolerance_m=0.002)
    babbler = GoalBabbling(arm, np.random.default_rng(3), config, _Seeker(arm))
    theta = arm.mid_posture()
    at_home = []
    for step in range(3000):
        if np.allclose(theta, arm.mid_posture(), atol=0.006):
            at_home.append(step)
        theta = arm.step(theta, babbler.command(theta))
    # Goals reached well before goal_every, each followed by the trip home.
    assert babbler.goals >= 5 and babbler.reached >= babbler.goals - 1
    visits = np.flatnonzero(np.diff(at_home) > 1)
    assert len(visits) >= babbler.goals - 2


def test_goal_babbling_without_home_or_tolerance_spends_goal_every_steps_on_each_goal():
    arm = KatanaArm()
    config = BabblingConfig(mode='goal', goal_every=50, goal_noise=0.0)
    babbler = GoalBabbling(arm, np.random.default_rng(3), config, _Seeker(arm))
    theta = arm.mid_posture()
    for _ in range(500):
        theta = arm.step(theta, babbler.command(theta))
    assert babbler.goals == 10 and babbler.reached == 0


def test_each_models_exploration_has_its_own_stream_apart_from_the_babblings():
    draws = {name: exploration_generator(5, name).random(4) for name in ('AS', 'DSM')}
    shared = np.random.default_rng(np.random.SeedSequence(5).spawn(3)[0]).random(4)
    assert not np.array_equal(draws['AS'], draws['DSM'])
    assert not np.array_equal(draws['DSM'], shared)
    np.testing.assert_array_equal(draws['AS'], exploration_generator(5, 'AS').random(4))
    with pytest.raises(ConfigError, match='goal_models'):
        BabblingConfig(goal_models=('RL',))
