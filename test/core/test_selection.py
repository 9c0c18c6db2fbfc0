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

"""Action selection: the single-arm plain-Python path chooses as the batched one; support."""

from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.katana import KatanaArm
from katana_sm.core.selection import (all_commands, both, choose_commands, choose_one_jointwise,
                                      limit_checker, limit_mask, posture_penalty,
                                      support_checker)
import numpy as np
import pytest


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


def _band(points):
    """A support that is the band |theta_0 - 0.5| <= 0.1 (its distance, L1 on joint 0)."""
    return np.maximum(np.abs(np.asarray(points)[..., 0] - 0.5) - 0.1, 0.0)


@pytest.mark.parametrize('select', ['exhaustive', 'jointwise'])
def test_support_refuses_leaving_it_allows_coming_back_and_keeping_still(select):
    step = np.array([0.05, 0.05])
    theta = np.array([[0.58, 0.5],    # inside, a step of +0.05 on joint 0 leaves
                      [0.75, 0.5]])   # outside: only the way back is open
    allowed = support_checker(theta, step, select, _band, radius=0.01)
    if select == 'exhaustive':
        combos = all_commands(2)
        ok = allowed(combos[None]).all(axis=2)
        by_command = {tuple(c): ok[:, i].tolist() for i, c in enumerate(combos)}
        assert by_command[(0.0, 0.0)] == [True, True]
        assert by_command[(1.0, 0.0)] == [False, False]
        assert by_command[(-1.0, 0.0)] == [True, True]
        assert by_command[(0.0, 1.0)] == [True, False]   # outside, not nearer: refused
        assert by_command[(1.0, 1.0)] == [False, False]
    else:
        ok = allowed(np.array([0.0, -1.0, 1.0])[None, None, :])  # (b, joint, candidate)
        assert ok.shape == (2, 2, 3)
        assert ok[:, 0].tolist() == [[True, True, False], [True, True, False]]
        assert ok[:, 1].tolist() == [[True, True, True], [True, False, False]]


def test_support_changes_the_choice_the_laws_alone_would_make():
    # The laws say +1 on joint 0 brings the hand to the target; the support forbids it.
    moves = np.array([[[1.0, 0.0], [0.0, 0.3]]])
    x_hand, x_target = np.zeros((1, 2)), np.array([[1.0, 0.3]])
    theta, step = np.array([[0.6, 0.5]]), np.array([0.05, 0.05])
    free = choose_commands(moves, x_hand, x_target, 'exhaustive')
    held = choose_commands(moves, x_hand, x_target, 'exhaustive',
                           allowed=support_checker(theta, step, 'exhaustive', _band, 0.01))
    assert free.tolist() == [[1.0, 1.0]]
    assert held.tolist() == [[0.0, 1.0]]


def test_both_passes_only_what_each_passes():
    def first(c):
        return c > 0

    def second(c):
        return c < 2
    c = np.arange(4)
    assert both(first, second)(c).tolist() == [False, True, False, False]
    assert both(None, second) is second and both(first, None) is first


@pytest.mark.parametrize('select, expected', [
    ('jointwise', ([1.0, -0.4], [-0.3, 1.0])),  # each joint its own fraction
    ('exhaustive', ([1.0, 0.0], [0.0, 1.0]))])  # one fraction per combination
def test_adaptive_magnitude_is_a_fraction_of_a_step_never_more(select, expected):
    # Each joint moves the hand 0.01 along its own axis per step; the targets are
    # several steps away along one axis and less than a step along the other.
    moves = np.array([[[0.01, 0.0], [0.0, 0.01]]])
    hand = np.zeros((1, 2))
    for target, want in zip(([0.05, -0.004], [-0.003, 0.2]), expected):
        command = choose_commands(moves, hand, np.array([target]), select,
                                  magnitude='adaptive')[0]
        np.testing.assert_allclose(command, want, rtol=1e-9)


def test_a_joint_within_half_a_step_of_a_limit_is_not_pushed_towards_it():
    step = np.array([0.01])
    candidates = np.array([-1.0, 0.0, 1.0])
    for theta, allowed in ((1.0 - 0.3 * 0.01, [True, True, False]),
                           (1.0 - 0.7 * 0.01, [True, True, True]),
                           (0.3 * 0.01, [False, True, True]),
                           (0.7 * 0.01, [True, True, True])):
        assert limit_mask(np.array([theta]), candidates, step).tolist() == allowed, theta


def test_exhaustive_selection_refuses_a_combination_if_any_of_its_joints_is_refused():
    # Up and right is best, but joint 0 sits at its upper limit: only joint 1 goes.
    moves = np.array([[[0.01, 0.0], [0.0, 0.01]]])
    theta_n = np.array([[1.0, 0.5]])
    allowed = limit_checker(theta_n, np.array([0.005, 0.005]), 'exhaustive')
    command = choose_commands(moves, np.zeros((1, 2)), np.array([[1.0, 1.0]]), 'exhaustive',
                              allowed=allowed)[0]
    assert command.tolist() == [0.0, 1.0]


def test_of_combinations_that_land_alike_the_one_moving_fewer_joints_is_chosen():
    # Joint 0 alone, or joint 1 forward and joint 0 back, both land on the target.
    moves = np.array([[[0.25], [0.5]]])
    command = choose_commands(moves, np.zeros((1, 1)), np.array([[0.25]]), 'exhaustive')[0]
    assert command.tolist() == [1.0, 0.0]


@pytest.mark.parametrize('select', ['exhaustive', 'jointwise'])
@pytest.mark.parametrize('adaptive', [False, True])
def test_a_posture_penalty_costs_each_step_its_weight_times_its_distance_gained(
        select, adaptive):
    step = np.array([0.05, 0.02])
    theta = np.array([[0.75, 0.5], [0.52, 0.3]])  # beyond the band, and inside it
    weights = np.array([2.0, 0.5])
    penalty = posture_penalty(theta, step, select, _band, weights)
    rng = np.random.default_rng(3)
    if select == 'exhaustive':
        combos = all_commands(2)
        fraction = rng.uniform(0.0, 1.0, (2, len(combos))) if adaptive else None
        cost = penalty(combos[None], fraction)
        assert cost.shape == (2, len(combos))
        for b in range(2):
            for c, command in enumerate(combos):
                f = 1.0 if fraction is None else fraction[b, c]
                after = _band(theta[b] + f * command * step)
                want = weights[b] * (after - _band(theta[b]))
                assert cost[b, c] == pytest.approx(want, abs=1e-15)
        assert np.all(cost[:, 0] == 0.0)  # keeping still costs nothing
    else:
        fraction = rng.uniform(0.0, 1.0, (2, 2, 3)) if adaptive else None
        cost = penalty(np.array([0.0, -1.0, 1.0])[None, None, :], fraction)
        assert cost.shape == (2, 2, 3)
        for b in range(2):
            for joint in range(2):
                for c, sign in enumerate((0.0, -1.0, 1.0)):
                    f = 1.0 if fraction is None else fraction[b, joint, c]
                    after = _band(theta[b] + f * sign * step * np.eye(2)[joint])
                    want = weights[b] * (after - _band(theta[b]))
                    assert cost[b, joint, c] == pytest.approx(want, abs=1e-15)
    if not adaptive:
        # Beyond the band, -1 on joint 0 comes nearer (a gain), +1 goes farther (a cost);
        # inside it, where every step stays within the band, nothing costs anything.
        minus, plus = ((combos.tolist().index([-1.0, 0.0]), combos.tolist().index([1.0, 0.0]))
                       if select == 'exhaustive' else ((0, 1), (0, 2)))
        assert cost[0][minus] == pytest.approx(-2.0 * 0.05, abs=1e-15)
        assert cost[0][plus] == pytest.approx(2.0 * 0.05, abs=1e-15)
        assert np.all(cost[1] == 0.0)


def test_a_posture_penalty_picks_among_near_equal_reaches_the_one_that_stays_known():
    # Both joints move the hand toward the target, joint 0 a little better; only joint
    # 1's step keeps the posture within the band.
    moves = np.array([[[0.1], [0.099]]])
    x_hand, x_target = np.zeros((1, 1)), np.array([[0.1]])
    theta, step = np.array([[0.59, 0.5]]), np.array([0.05, 0.05])
    free = choose_commands(moves, x_hand, x_target, 'exhaustive')
    assert free.tolist() == [[1.0, 0.0]]
    penalty = posture_penalty(theta, step, 'exhaustive', _band, [0.05])
    held = choose_commands(moves, x_hand, x_target, 'exhaustive', penalty=penalty)
    assert held.tolist() == [[0.0, 1.0]]
    # Where the reach itself differs by more than the cost, the reach wins.
    x_far = np.array([[0.2]])
    assert choose_commands(moves, x_hand, x_far, 'exhaustive', penalty=penalty).tolist() == \
        [[1.0, 1.0]]
