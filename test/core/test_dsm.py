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

"""The dynamic sensory-motor strategy (DSM): recruitment, its laws, acting, checkpoints."""

from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor, local_linear_laws
from katana_sm.core.katana import KatanaArm
from katana_sm.core.saw import nearest_k
from katana_sm.core.toy import ToyArm
import numpy as np
import pytest


def babble_linear(body, models, steps, rng, one_joint=False):
    theta = body.mid_posture()
    command = np.zeros(body.n_joints)
    for t in range(steps):
        if t % 7 == 0:
            command = rng.integers(-1, 2, body.n_joints).astype(float)
            if one_joint:
                command[rng.integers(body.n_joints)] = 0.0
        # Turn back before a limit: these tests are about free motion.
        near_high = theta + command * body.space.step > np.asarray(body.space.joint_high) - 0.05
        near_low = theta + command * body.space.step < np.asarray(body.space.joint_low) + 0.05
        command = np.where(near_high | near_low, -command, command)
        x = body.forward(theta)
        for m in models:
            m.learn(theta, command, x)
        theta = body.step(theta, command)
    return theta


def test_dsm_learns_a_law_in_one_shot_at_recruitment():
    body = ToyArm()
    model = DynamicSensoryMotor(body.space, DSMConfig(vigilance=0.1, lms_rate=0.0))
    theta = np.zeros(1)
    for _ in range(30):
        x = body.forward(theta)
        model.learn(theta, [1.0], x)
        theta = body.step(theta, [1.0])
    assert model.n_neurons == 1
    assert model.laws(0)[0, 0] == pytest.approx(0.5 * 0.01)


def test_dsm_recruits_one_neuron_per_moving_joint_and_their_sum_matches(linear_body):
    model = DynamicSensoryMotor(linear_body.space, DSMConfig(vigilance=1e-6))
    theta = linear_body.mid_posture()
    command = np.array([1.0, -1.0])
    model.learn(theta, command, linear_body.forward(theta))
    nxt = linear_body.step(theta, command)
    model.learn(nxt, command, linear_body.forward(nxt))
    assert model.neurons_per_layer == [1, 1]
    predicted = model.predict(theta, command)
    observed = linear_body.forward(nxt) - linear_body.forward(theta)
    np.testing.assert_allclose(predicted, observed, atol=1e-12)


def test_dsm_does_not_recruit_in_a_layer_whose_joint_did_not_move(linear_body):
    model = DynamicSensoryMotor(linear_body.space, DSMConfig(vigilance=1e-6))
    theta = linear_body.mid_posture()
    command = np.array([0.0, 1.0])
    model.learn(theta, command, linear_body.forward(theta))
    nxt = linear_body.step(theta, command)
    model.learn(nxt, command, linear_body.forward(nxt))
    assert model.neurons_per_layer == [0, 1]


@pytest.mark.parametrize('select', ['jointwise', 'exhaustive'])
def test_dsm_learned_jacobian_reaches_a_target_on_a_linear_body(linear_body, select):
    rng = np.random.default_rng(0)
    model = DynamicSensoryMotor(linear_body.space, DSMConfig(vigilance=0.01, select=select))
    # One joint at a time, so that each recruitment sees one column of the Jacobian.
    babble_linear(linear_body, [model], 3000, rng, one_joint=True)
    np.testing.assert_allclose(model.jacobian(linear_body.mid_posture()), linear_body.matrix,
                               atol=0.05)
    target = linear_body.forward(np.array([0.4, -0.3]))
    theta = linear_body.mid_posture()
    for _ in range(150):
        theta = linear_body.step(theta, model.act(theta, linear_body.forward(theta), target))
    assert np.linalg.norm(linear_body.forward(theta) - target) < 0.02


def test_dsm_a_new_reward_is_a_new_task_without_new_learning(linear_body):
    rng = np.random.default_rng(0)
    model = DynamicSensoryMotor(linear_body.space, DSMConfig(vigilance=0.01))
    babble_linear(linear_body, [model], 2000, rng)
    theta = linear_body.mid_posture()
    x = linear_body.forward(theta)
    target = x + np.array([0.5, 0.0])
    toward = model.act(theta, x, target)
    n_before = model.n_neurons
    model.reward = lambda x_pred, x_t: np.linalg.norm(np.asarray(x_pred) - x_t, axis=-1)
    away = model.act(theta, x, target)
    assert model.n_neurons == n_before
    assert np.linalg.norm(linear_body.forward(theta + away * 0.01) - target) > \
        np.linalg.norm(linear_body.forward(theta + toward * 0.01) - target)


def test_dsm_respecting_limits_never_pushes_a_joint_at_its_limit():
    body = ToyArm()
    model = DynamicSensoryMotor(body.space, DSMConfig(respect_limits=True, vigilance=0.01))
    model.learn([0.5], [1.0], [0.25])
    model.learn([0.51], [1.0], [0.265])  # a law of +1.5 is learned
    assert model.act([1.0], [1.0], [1.5]).tolist() == [0.0]
    free = DynamicSensoryMotor(body.space, DSMConfig(vigilance=0.01))
    free.learn([0.5], [1.0], [0.25])
    free.learn([0.51], [1.0], [0.265])
    assert free.act([1.0], [1.0], [1.5]).tolist() == [1.0]


def test_dsm_adaptive_magnitude_does_not_overshoot():
    body = ToyArm()
    model = DynamicSensoryMotor(body.space, DSMConfig(magnitude='adaptive', vigilance=1e-6))
    model.learn([0.1], [1.0], body.forward([0.1]))
    model.learn([0.11], [1.0], body.forward([0.11]))
    command = model.act([0.2], body.forward([0.2]), body.forward([0.2]) + 0.001)
    assert 0.0 < command[0] < 1.0
    assert command[0] == pytest.approx(0.001 / 0.005)


def test_dsm_support_distance_follows_the_prototypes_recruited_since(linear_body):
    model = DynamicSensoryMotor(linear_body.space, DSMConfig(support_radius=0.05))
    far = np.array([0.9, 0.9])
    assert model.support_distance()(far) == 0.0  # nothing learned: nothing refused
    for layer, proto in ((0, [0.1, 0.1]), (1, [0.9, 0.8])):
        model.layers[layer].recruit(np.array(proto))
        model._laws[layer].append(np.zeros(2))
        model._counts[layer].append(1.0)
        if layer == 0:
            assert model.support_distance()(far) == pytest.approx(1.6)
    assert model.support_distance()(far) == pytest.approx(0.1)


@pytest.mark.parametrize('key, value', [('layer0/prototypes', np.zeros((1, 3))),
                                        ('layer0/laws', np.zeros((2, 2))),
                                        ('layer0/counts', np.ones(2))])
def test_dsm_refuses_a_checkpoint_whose_arrays_do_not_fit_naming_the_array(linear_body, key,
                                                                           value):
    model = DynamicSensoryMotor(linear_body.space)
    model.layers[0].recruit(np.zeros(2))
    model._laws[0].append(np.zeros(2))
    model._counts[0].append(1.0)
    state = dict(model.state_dict())
    state[key] = value
    with pytest.raises(ValueError, match=f'{key} has shape'):
        DynamicSensoryMotor.from_state_dict(state)


def test_dsm_count_schedule_averages_a_new_laws_samples_then_tracks_at_the_rate():
    body = ToyArm()
    config = DSMConfig(vigilance=0.5, lms_rate=0.05, lms_schedule='count')
    model = DynamicSensoryMotor(body.space, config)
    # One law of 0, as if just recruited from a still sample; the vigilance is too
    # wide for the moves below to recruit another.
    model.layers[0].recruit(np.array([0.0]))
    model._laws[0].append(np.array([0.0]))
    model._counts[0].append(1.0)
    moves = [0.010, 0.020, 0.030, 0.040]
    theta, x = np.zeros(1), np.zeros(1)
    for move in moves:
        model.learn(theta, [1.0], x)
        x = x + move
    model.learn(theta, [1.0], x)
    # LMS steps at 1/2, 1/3, 1/4, 1/5: the law is the mean of every sample it saw.
    assert model.n_neurons == 1
    assert model.laws(0)[0, 0] == pytest.approx(np.mean([0.0] + moves))
    # The counts are part of the checkpoint.
    again = DynamicSensoryMotor.from_state_dict(model.state_dict())
    assert again._counts[0].array[0, 0] == 5.0
    # Past 1 / lms_rate samples a law tracks at lms_rate.
    for _ in range(40):
        model.learn(theta, [1.0], x)
        x = x + 0.05
    assert model.laws(0)[0, 0] == pytest.approx(0.05, abs=0.01)


def test_dsm_local_linear_laws_are_the_gaussian_weighted_ridge_fit_they_document():
    # A curved field, so the weights matter: solved here as an augmented least squares.
    rng = np.random.default_rng(5)
    protos = rng.uniform(-1.0, 1.0, (1, 6, 2))
    laws = np.sin(3.0 * protos) + protos[..., ::-1] ** 2
    query = np.array([[0.1, -0.2]])
    d = np.abs(protos - query[:, None, :]).sum(axis=2)
    bandwidth, ridge = 0.7, 0.01
    w = np.exp(-(d[0] / (bandwidth * d[0].max())) ** 2)
    design = np.hstack([np.ones((6, 1)), protos[0] - query])
    rows = np.vstack([design * np.sqrt(w)[:, None],
                      np.hstack([np.zeros((2, 1)), np.sqrt(ridge) * np.eye(2)])])
    values = np.vstack([laws[0] * np.sqrt(w)[:, None], np.zeros((2, 2))])
    expected = np.linalg.lstsq(rows, values, rcond=None)[0][0]
    np.testing.assert_allclose(local_linear_laws(protos, laws, d, query, bandwidth, ridge)[0],
                               expected, rtol=1e-8, atol=1e-10)


def test_dsm_local_linear_laws_read_a_linear_field_exactly_between_and_beyond_prototypes():
    rng = np.random.default_rng(2)
    protos = rng.random((1, 30, 2))
    slope = np.array([[0.3, -0.2], [0.1, 0.4]])
    laws = 0.5 + protos @ slope
    for query in (np.array([[0.5, 0.5]]), np.array([[1.2, -0.1]])):
        dist = np.abs(protos - query[:, None, :]).sum(axis=2)
        fit = local_linear_laws(protos, laws, dist, query, bandwidth=1.5, ridge=0.0)
        np.testing.assert_allclose(fit, 0.5 + query @ slope, atol=1e-9)
    # Padding (NaN distances) is ignored; a row of padding alone gives zeros.
    padded = np.concatenate([protos, np.full((1, 5, 2), 7.0)], axis=1)
    dist = np.concatenate([np.abs(protos - 0.5).sum(axis=2), np.full((1, 5), np.nan)], axis=1)
    padded_laws = np.concatenate([laws, np.full((1, 5, 2), 9.0)], axis=1)
    np.testing.assert_allclose(
        local_linear_laws(padded, padded_laws, dist, np.full((1, 2), 0.5), 1.5, 0.0),
        0.5 + np.array([[0.5, 0.5]]) @ slope, atol=1e-9)
    assert np.all(local_linear_laws(padded, padded_laws, np.full((1, 35), np.nan),
                                    np.full((1, 2), 0.5), 1.5, 0.0) == 0.0)


def test_dsm_local_linear_laws_are_nearer_the_true_jacobian_than_the_winners():
    # The true law at 2000 scattered prototypes per layer, so that what is measured
    # is how the laws are read between them, not how they were learned.
    arm = KatanaArm()
    rng = np.random.default_rng(0)
    winner = DynamicSensoryMotor(arm.space, DSMConfig(vigilance=0.003))
    for i, layer in enumerate(winner.layers):
        prototypes = rng.random((2000, 4))
        for p in prototypes:
            layer.recruit(p)
        winner._laws[i].load(arm.jacobian(arm.space.denormalise_joints(prototypes))[:, :, i]
                             * arm.space.step / arm.space.sensor_scale)
        winner._counts[i].load(np.ones((2000, 1)))
    fitted = DynamicSensoryMotor.from_state_dict(winner.state_dict())
    fitted.config = DSMConfig(vigilance=0.003, interpolation='local_linear')
    probes = arm.space.denormalise_joints(rng.random((60, 4)))

    def error(model):
        return np.mean([np.linalg.norm(model.jacobian(t) - arm.jacobian(t)) /
                        np.linalg.norm(arm.jacobian(t)) for t in probes])
    assert error(fitted) < 0.8 * error(winner)


def _dsm_with_old_laws(learn_interpolated):
    """A 1-DOF DSM whose prototypes at 0.05, 0.15, ..., 0.95 all hold the law 0.01."""
    body = ToyArm()
    # The vigilance is too wide for the moves below to recruit: only LMS steps.
    model = DynamicSensoryMotor(body.space, DSMConfig(
        vigilance=0.5, lms_rate=0.1, interpolation='local_linear', neighbours=6,
        learn_interpolated=learn_interpolated))
    for p in np.arange(0.05, 1.0, 0.1):
        model.layers[0].recruit(np.array([p]))
        model._laws[0].append(np.array([0.01]))
        model._counts[0].append(1.0)
    return model


@pytest.mark.parametrize('learn_interpolated', [False, True])
def test_dsm_learning_interpolated_laws_corrects_the_old_laws_it_acts_with(learn_interpolated):
    # The body changed: at 0.42 a command of +1 now moves the hand by 0.03, not 0.01.
    model = _dsm_with_old_laws(learn_interpolated)
    theta, x = np.array([0.42]), np.array([0.2])
    for _ in range(100):
        model.learn(theta, [1.0], x)
        x = x + 0.03
    assert model.n_neurons == 10
    read = model.laws_at(np.array([0.42]))[0, 0]
    laws = model.laws(0)[:, 0]
    if learn_interpolated:
        # The law acting reads there is the new one, and the old laws around moved.
        assert read == pytest.approx(0.03, abs=1e-4)
        assert np.all(laws[[3, 4]] > 0.02)
    else:
        # Only the winner (the prototype at 0.45) moved: the fit still blends old laws.
        assert laws[4] == pytest.approx(0.03, abs=1e-4)
        assert np.all(np.delete(laws, 4) == 0.01)
        assert read < 0.025
    # Far from the posture the old laws stay (the fit's weights vanish there).
    assert laws[9] == pytest.approx(0.01, abs=2e-3)


def test_dsm_learns_with_the_winners_unless_told_and_with_winner_laws_the_paper_way():
    assert DSMConfig().learn_interpolated is False
    with pytest.raises(ValueError, match='learn_interpolated'):
        DSMConfig(learn_interpolated=True, interpolation='local_linear', lms_schedule='count')
    # With the winners read, learning the laws as read is the paper's learning.
    rng = np.random.default_rng(3)
    arm = KatanaArm()
    models = [DynamicSensoryMotor(arm.space, DSMConfig(vigilance=0.003, learn_interpolated=f))
              for f in (False, True)]
    babbler = RandomBabbling(arm.space, rng)
    theta = arm.mid_posture()
    for _ in range(500):
        command = babbler.command(theta)
        for model in models:
            model.learn(theta, command, arm.forward(theta))
        theta = arm.step(theta, command)
    for i in range(arm.n_joints):
        np.testing.assert_array_equal(models[0].laws(i), models[1].laws(i))


def test_dsm_neighbour_lists_stay_the_exact_nearest_while_it_recruits():
    arm = KatanaArm()
    model = DynamicSensoryMotor(arm.space, DSMConfig(vigilance=0.003,
                                                     interpolation='local_linear'))
    babbler = RandomBabbling(arm.space, np.random.default_rng(0))
    theta = arm.mid_posture()
    for _ in range(3000):
        command = babbler.command(theta)
        model.learn(theta, command, arm.forward(theta))
        theta_n = arm.space.normalise_joints(theta)
        for i, layer in enumerate(model.layers):
            assert model._neighbours(i, theta_n)[0].tolist() == \
                nearest_k(layer, theta_n, 24)[0].tolist()
        theta = arm.step(theta, command)
    assert model.n_neurons > 4 * 24


@pytest.mark.parametrize('interpolation', ['winner', 'local_linear'])
def test_dsm_learns_with_the_winners_a_full_search_finds_though_acting_searched_first(
        interpolation):
    # Acting at a posture keeps its winners for learning there one step later; what
    # was recruited in between must still win where it is nearer.
    from katana_sm.core.saw import winners_at
    arm = KatanaArm()
    model = DynamicSensoryMotor(arm.space, DSMConfig(vigilance=0.003,
                                                     interpolation=interpolation))
    babbler = RandomBabbling(arm.space, np.random.default_rng(3))
    target = arm.forward(arm.mid_posture() + 0.3)
    theta, hits, grown = arm.mid_posture(), 0, 0
    for _ in range(1500):
        command = babbler.command(theta)
        model.act(theta, arm.forward(theta), target)
        if model._prev is not None:
            p_theta = model._prev[0]
            kept = [e for e in model._seen if np.array_equal(e[0], p_theta)]
            hits += bool(kept)
            grown += bool(kept) and kept[0][2] != [len(layer) for layer in model.layers]
            expected = [k for k, _ in winners_at(model.layers, p_theta)]
            assert model._winner_laws(p_theta)[1].tolist() == expected
        model.learn(theta, command, arm.forward(theta))
        theta = arm.step(theta, command)
    # Every step reused acting's search; in many a layer had grown since.
    assert hits == 1499 and grown > 100, (hits, grown)
    # A prototype recruited right at the posture, after the search there, wins.
    theta_n = arm.space.normalise_joints(theta)
    model.act(theta, arm.forward(theta), target)
    layer = model.layers[0]
    layer.recruit(theta_n)
    model._laws[0].append(np.zeros(arm.space.n_sensors))
    model._counts[0].append(1.0)
    assert model._winner_laws(theta_n)[1][0] == len(layer) - 1


def test_dsm_fits_its_layers_in_one_batch_as_one_by_one():
    # learn_interpolated fits every moved layer: batched where the layers have as many
    # neighbours, one by one otherwise; the weights must be those of each layer alone.
    from katana_sm.core.dsm import local_linear_weights
    arm = KatanaArm()
    config = DSMConfig(vigilance=0.003, interpolation='local_linear', learn_interpolated=True)
    model = DynamicSensoryMotor(arm.space, config)
    babbler = RandomBabbling(arm.space, np.random.default_rng(5))
    theta, checked, mixed = arm.mid_posture(), 0, 0
    for step in range(1500):
        command = babbler.command(theta)
        model.learn(theta, command, arm.forward(theta))
        theta = arm.step(theta, command)
        if step % 25:
            continue
        theta_n = arm.space.normalise_joints(theta)
        fits = model._fits(theta_n, np.arange(arm.n_joints))
        mixed += len({len(index) for _, index, _ in fits}) > 1
        for i, index, h in fits:
            index_alone, d = model._neighbours(i, theta_n)
            alone = local_linear_weights(model.layers[i].prototypes[index_alone][None],
                                         d[None], theta_n[None], config.bandwidth,
                                         config.ridge)[0]
            assert index.tolist() == index_alone.tolist()
            np.testing.assert_allclose(h, alone, rtol=1e-12, atol=1e-15)
            checked += 1
        assert [f[0] for f in fits] == sorted(f[0] for f in fits)
    assert checked > 100 and mixed > 0
