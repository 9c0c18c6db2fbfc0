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
The combined strategy's own: its switching rule branch by branch, its parts' learning.

What every strategy passes (state round trip, batched policy on short tasks, its place
in the harness and the graph) is in test_strategies.py; here the rule of
:class:`katana_sm.core.combined.SwitchRule`, that its AS and DSM learn exactly what
standalone ones learn from the same stream, and that its batched policy takes the
single model's choices where all three parts act.
"""

import dataclasses

from katana_sm.core.absolute import AbsoluteStrategy
from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.combined import (AS, CombinedConfig, CombinedStrategy, distances, DSM,
                                     RL, SwitchRule)
from katana_sm.core.config import ConfigError
from katana_sm.core.defaults import ArmConfig
from katana_sm.core.dsm import DynamicSensoryMotor
from katana_sm.core.reaching import LoopPolicy, make_continuous_task, run_continuous_batch
from katana_sm.core.strategies import strategy
from katana_sm.experiments import katana
import numpy as np
import pytest

ARM = ArmConfig().body()
COMBINED = strategy('COMBINED')
RULE = CombinedConfig(window=4, progress_m=0.01, far_m=0.05, as_steps=6, rl_steps=3)
FAR, NEAR = 0.5, 0.01


def drive(rule, distances_seen, commands=None):
    """Run one arm's rule over ``distances_seen``; return the modes and RL restarts."""
    modes, restarts = [], []
    for k, d in enumerate(distances_seen):
        (mode,), (restart,) = rule.choose([0], [d])
        modes.append(int(mode))
        restarts.append(bool(restart))
        command = np.ones((1, 4)) if commands is None else commands[k][None]
        rule.acted([0], command)
    return modes, restarts


def test_dsm_acts_while_it_makes_progress():
    rule = SwitchRule(RULE, 1)
    # 5 mm a step: 20 mm over the window of 4, more than progress_m.
    modes, _ = drive(rule, FAR - 0.005 * np.arange(60))
    assert modes == [DSM] * 60


def test_dsm_is_never_stalled_on_a_target_within_far_m():
    rule = SwitchRule(RULE, 1)
    modes, _ = drive(rule, [NEAR] * 40)
    assert modes == [DSM] * 40


def test_a_stall_far_from_the_target_hands_over_to_as_after_a_full_window():
    rule = SwitchRule(RULE, 1)
    modes, restarts = drive(rule, [FAR] * 6)
    # Four steps of DSM fill the window (its five distances); the fifth finds no progress.
    assert modes == [DSM] * 4 + [AS] * 2
    assert not any(restarts)
    # Progress of less than progress_m is a stall too.
    rule = SwitchRule(RULE, 1)
    modes, _ = drive(rule, FAR - 0.002 * np.arange(6))
    assert modes == [DSM] * 4 + [AS] * 2


def test_as_hands_back_to_dsm_when_its_command_is_zero():
    rule = SwitchRule(RULE, 1)
    commands = [np.ones(4)] * 5 + [np.zeros(4)] + [np.ones(4)] * 2
    modes, _ = drive(rule, [FAR] * 8, commands)
    # AS acted at step 5 and stood still: DSM acts next, with an empty window.
    assert modes == [DSM] * 4 + [AS, AS] + [DSM, DSM]


def test_as_hands_back_when_the_hand_comes_within_far_m():
    rule = SwitchRule(RULE, 1)
    modes, _ = drive(rule, [FAR] * 6 + [NEAR] * 3)
    assert modes == [DSM] * 4 + [AS] * 2 + [DSM] * 3


def test_as_hands_back_after_as_steps():
    rule = SwitchRule(RULE, 1)
    # 5 mm a step under AS: progress, but the rule gives AS as_steps at most.
    seen = [FAR] * 5 + list(FAR - 0.005 * np.arange(1, 8))
    modes, _ = drive(rule, seen)
    assert modes == [DSM] * 4 + [AS] * 6 + [DSM] * 2


def test_a_second_stall_before_the_target_is_reached_hands_over_to_rl_started_afresh():
    rule = SwitchRule(RULE, 1)
    commands = [np.ones(4)] * 4 + [np.zeros(4)] + [np.ones(4)] * 20
    modes, restarts = drive(rule, [FAR] * 25, commands)
    # DSM 4, AS 1 (there at once), DSM 4 more, stall: RL for rl_steps, then DSM again.
    assert modes[:16] == [DSM] * 4 + [AS] + [DSM] * 4 + [RL] * 3 + [DSM] * 4
    assert [k for k, r in enumerate(restarts) if r] == [9]
    # The third stall goes to AS again: they alternate while the target is not reached.
    assert modes[16] == AS
    assert rule.fallbacks[0] == 3


def test_rl_hands_back_when_the_hand_comes_within_far_m():
    rule = SwitchRule(RULE, 1)
    commands = [np.ones(4)] * 4 + [np.zeros(4)] + [np.ones(4)] * 20
    modes, _ = drive(rule, [FAR] * 10 + [NEAR] * 2, commands)
    assert modes == [DSM] * 4 + [AS] + [DSM] * 4 + [RL] + [DSM] * 2


def test_coming_within_far_m_starts_the_fallbacks_again_from_as():
    rule = SwitchRule(RULE, 1)
    # Stall, AS, the hand within far_m, then a new far target and a stall again: AS.
    seen = [FAR] * 5 + [NEAR] + [FAR] * 6
    modes, restarts = drive(rule, seen)
    # The window DSM starts at the near distance: no progress from there is a stall.
    assert modes == [DSM] * 4 + [AS] + [DSM] * 4 + [AS] * 3
    assert not any(restarts)
    assert rule.fallbacks[0] == 1


def test_reset_starts_the_trial_over_and_state_round_trips():
    rule = SwitchRule(RULE, 2)
    drive(rule, [FAR] * 6)
    assert rule.mode[0] == AS and rule.chosen[0].tolist() == [4, 2, 0]
    other = SwitchRule(RULE, 2)
    other.load(rule.state())
    assert all(np.array_equal(a, b) for a, b in zip(rule.state().values(),
                                                    other.state().values()))
    rule.reset([0])
    assert rule.mode[0] == DSM and rule.seen[0] == 0 and rule.chosen[0].sum() == 0
    with pytest.raises(ValueError, match='rule/mode'):
        SwitchRule(RULE, 3).load(other.state())


def test_the_rule_over_many_arms_is_each_arm_alone():
    rng = np.random.default_rng(5)
    seen = np.abs(FAR + np.cumsum(rng.normal(0.0, 0.01, (7, 80)), axis=1))
    seen[:, 40:45] = NEAR
    zero = rng.random((7, 80)) < 0.3
    together = SwitchRule(RULE, 7)
    alone = [SwitchRule(RULE, 1) for _ in range(7)]
    for t in range(80):
        # Arms in a changing order and subset, as a batch calls them.
        arms = rng.permutation(7)[:5]
        mode, restart = together.choose(arms, seen[arms, t])
        together.acted(arms, np.where(zero[arms, t, None], 0.0, 1.0) * np.ones((5, 4)))
        for j, a in enumerate(arms):
            (m,), (r,) = alone[a].choose([0], [seen[a, t]])
            alone[a].acted([0], np.full((1, 4), 0.0 if zero[a, t] else 1.0))
            assert (m, r) == (mode[j], restart[j]), (t, a)
    assert set(together.mode) <= {DSM, AS, RL} and together.chosen.sum() == 5 * 80


def test_its_config_is_checked_naming_the_key():
    for key, value in (('window', 0), ('progress_m', -1.0), ('far_m', float('nan')),
                       ('as_steps', 2.5), ('rl_steps', True)):
        with pytest.raises(ConfigError, match=f"'{key}'"):
            CombinedConfig(**{key: value})
    with pytest.raises(ConfigError, match="'combined.dsm.select'"):
        katana.make_config({'combined.dsm.select': 'nearest'})
    config = katana.make_config({'combined.far_m': '0.03', 'combined.as.vigilance': '0.98'})
    assert config.combined.far_m == 0.03 and config.combined.as_.vigilance == 0.98
    assert config.as_.vigilance == 0.99  # the standalone AS is another group


def test_every_profile_gives_its_parts_the_standalone_strategies_configuration():
    for profile in (None, 'best'):
        config = katana.make_config(profile=profile)
        assert config.combined.as_ == config.as_, profile
        assert config.combined.dsm == config.dsm, profile
        assert config.combined.rl == config.rl, profile


def babble(models, steps, seed=0, reset_at=()):
    """Feed every model of ``models`` the same random babbling of the Katana."""
    explorer = RandomBabbling(ARM.space, np.random.default_rng(seed))
    theta = ARM.mid_posture()
    for t in range(steps):
        if t in reset_at:
            for model in models:
                model.reset()
        command = explorer.command(theta)
        for model in models:
            model.learn(theta, command, ARM.forward(theta))
        theta = ARM.step(theta, command)
    return theta


def states_equal(a, b):
    a, b = a.state_dict(), b.state_dict()
    return sorted(a) == sorted(b) and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize('profile', [None, 'best'])
def test_its_as_and_dsm_learn_exactly_what_standalone_ones_learn_from_the_same_stream(profile):
    config = katana.make_config(profile=profile)
    combined = COMBINED.build(ARM.space, config.combined, np.random.default_rng(0))
    alone_as = AbsoluteStrategy(ARM.space, config.as_)
    alone_dsm = DynamicSensoryMotor(ARM.space, config.dsm)
    babble([combined, alone_as, alone_dsm], 1500, reset_at=(700,))
    assert alone_as.n_neurons > 10 and alone_dsm.n_neurons > 10
    assert states_equal(combined.parts['as'], alone_as)
    assert states_equal(combined.parts['dsm'], alone_dsm)
    assert combined.n_neurons == alone_as.n_neurons + alone_dsm.n_neurons
    # Reaching (learning off) changes neither, in it or alone.
    theta = ARM.mid_posture()
    target = ARM.forward(np.asarray(ARM.space.joint_high) * 0.5)
    combined.start_trial()
    for _ in range(30):
        theta = ARM.step(theta, combined.act(theta, ARM.forward(theta), target))
    assert states_equal(combined.parts['as'], alone_as)
    assert states_equal(combined.parts['dsm'], alone_dsm)


def test_sharing_its_parts_it_learns_through_them_once_and_a_copy_owns_its_own():
    config = katana.make_config()
    alone = COMBINED.build(ARM.space, config.combined, np.random.default_rng(0))
    shared = COMBINED.build(ARM.space, config.combined, np.random.default_rng(0))
    owners = [AbsoluteStrategy(ARM.space, config.as_), DynamicSensoryMotor(ARM.space, config.dsm)]
    shared.share('as', owners[0])
    shared.share('dsm', owners[1])
    # Each sample reaches the shared parts once, through their owners: fed twice, they
    # would recruit and fit other laws than the COMBINED that learns alone.
    babble([alone, shared] + owners, 1500, reset_at=(700,))
    assert owners[1].n_neurons > 10
    assert shared.parts['as'] is owners[0] and shared.parts['dsm'] is owners[1]
    assert states_equal(shared, alone)
    copy = CombinedStrategy.from_state_dict(shared.state_dict())
    assert copy.parts['dsm'] is not owners[1] and states_equal(copy, alone)
    babble([copy, alone], 50)
    assert states_equal(copy, alone)


def test_a_part_of_another_kind_configuration_or_history_is_not_shared():
    config = katana.make_config()
    combined = COMBINED.build(ARM.space, config.combined, np.random.default_rng(0))
    other = dataclasses.replace(config.dsm, vigilance=2 * config.dsm.vigilance)
    learned = AbsoluteStrategy(ARM.space, config.as_)
    babble([learned], 100)
    for group, model, words in (
            ('rl', combined.parts['rl'], 'only the learning parts'),
            ('as', DynamicSensoryMotor(ARM.space, config.dsm), 'must be a AbsoluteStrategy'),
            ('dsm', DynamicSensoryMotor(ARM.space, other), 'with its configuration'),
            ('as', learned, 'must be fresh')):
        with pytest.raises(ValueError, match=words):
            combined.share(group, model)
    assert not combined._shared


def test_the_distance_is_one_formula_for_one_arm_and_for_many():
    rng = np.random.default_rng(2)
    hands, goals = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    many = distances(hands, goals)
    assert all(distances(h[None], g[None])[0] == d for h, g, d in zip(hands, goals, many))
    np.testing.assert_allclose(many, np.linalg.norm(goals - hands, axis=1), rtol=1e-14)


def test_its_batched_policy_takes_the_single_models_choices_where_every_part_acts():
    # Little babbling, a rule that stalls soon: DSM, AS and RL all act in the task.
    config = CombinedConfig(window=5, progress_m=0.005, far_m=0.02, as_steps=30, rl_steps=15,
                            as_=COMBINED.defaults().as_, dsm=COMBINED.defaults().dsm)
    models = []
    for seed in (0, 1, 2):
        model = CombinedStrategy(ARM.space, config)
        babble([model], 400 + 200 * seed, seed=seed)
        COMBINED.seed_trial(model, 3, 400 + 200 * seed, False)
        models.append(model)
    task = make_continuous_task(ARM, np.random.default_rng(7), n_iterations=600, n_stops=6)
    singles = [type(m).from_state_dict(m.state_dict()) for m in models]
    batch = COMBINED.batch(models)
    batched = run_continuous_batch(batch, ARM, task)
    chosen = batch.rule.chosen.copy()
    alone = []
    for model in singles:
        alone.append(run_continuous_batch(LoopPolicy([model]), ARM, task)[0])
        # The batch's arm made the same choices, step for step counted.
        np.testing.assert_array_equal(model.rule.chosen[0], chosen[len(alone) - 1])
    assert np.all(chosen > 0), chosen
    np.testing.assert_allclose(batched, np.stack(alone), rtol=0, atol=1e-12)


def test_the_harness_gives_each_snapshot_the_generator_the_controller_gives_its_model():
    model = COMBINED.build(ARM.space, COMBINED.defaults(), np.random.default_rng(0))
    babble([model], 300)
    keys = [(1000, False), (2000, True)]
    seeded = katana._seeded_snapshots('COMBINED', [model, model], keys, 4)
    assert all(s is not model for s in seeded)
    for snapshot, (step, tool) in zip(seeded, keys):
        expected = COMBINED.trial_rng(4, step, tool)
        assert snapshot.rng.bit_generator.state == expected.bit_generator.state
        assert snapshot.parts['rl'].rng is snapshot.rng
    # Another stream than RL's own trials.
    assert COMBINED.trial_rng(4, 1000, False).random() != \
        strategy('RL').trial_rng(4, 1000, False).random()


def test_a_checkpoint_of_another_part_configuration_is_refused_naming_the_part():
    model = COMBINED.build(ARM.space, COMBINED.defaults(), np.random.default_rng(0))
    babble([model], 200)
    state = model.state_dict()
    other = AbsoluteStrategy(ARM.space, COMBINED.defaults().as_.__class__(vigilance=0.9))
    state.update({f'as/{k}': v for k, v in other.state_dict().items()})
    with pytest.raises(ValueError, match='the as part'):
        CombinedStrategy.from_state_dict(state)
    del state['dsm/model']
    with pytest.raises(ValueError, match='no dsm part'):
        CombinedStrategy.from_state_dict(state)


def test_a_trial_sets_its_own_goal_babbling_aside_and_ending_it_resumes_that_babbling():
    # Its own goal babbling acts through the rule and RL, so a trial in between (the
    # controller's; the harness reaches with snapshots) must leave them as they were.
    model = COMBINED.build(ARM.space, COMBINED.defaults(), np.random.default_rng(1))
    babble([model], 300)
    theta = ARM.mid_posture()
    target = ARM.forward(np.asarray(ARM.space.joint_low) * 0.5)
    for _ in range(40):
        theta = ARM.step(theta, model.act(theta, ARM.forward(theta), target))
    untouched = type(model).from_state_dict(model.state_dict(), rng=np.random.default_rng(2))
    model.start_trial()
    COMBINED.seed_trial(model, 0, 300, False)
    for _ in range(60):
        model.act(theta, ARM.forward(theta), ARM.forward(ARM.mid_posture()))
    assert not states_equal(model, untouched)
    model.end_trial()
    assert states_equal(model, untouched)
    for _ in range(40):
        hand = ARM.forward(theta)
        command = model.act(theta, hand, target)
        np.testing.assert_array_equal(command, untouched.act(theta, hand, target))
        theta = ARM.step(theta, command)
    model.end_trial()  # without a trial: nothing to restore
    assert states_equal(model, untouched)


def test_the_controller_core_ends_the_trial_when_the_reach_phase_ends():
    from katana_sm.core.controller import ControllerConfig, ControllerCore
    calls = []

    class Recording(CombinedStrategy):
        def start_trial(self):
            calls.append('start')
            super().start_trial()

        def end_trial(self):
            calls.append('end')
            super().end_trial()

    core = ControllerCore(Recording(ARM.space, COMBINED.defaults()), ControllerConfig())
    for phase in ('babble', 'reach', 'reach', 'babble', 'reach', 'tool', 'tool'):
        core.set_phase(phase)
    assert calls == ['start', 'end', 'start', 'end']
