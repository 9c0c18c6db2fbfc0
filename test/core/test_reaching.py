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

"""Reaching tasks, and the batched runners against the models' own act."""

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor, nearest_l1, support_tree
from katana_sm.core.katana import DEFAULT_TOOL_LENGTH_M, KatanaArm, SHOULDER_M
from katana_sm.core.nearest_inverse import NearestInverse
from katana_sm.core.oracle import Oracle
from katana_sm.core.reaching import (ASBatch, batch_policy, DSMBatch, LoopPolicy,
                                     make_continuous_task, make_static_task, NNBatch, OracleBatch,
                                     RLBatch, run_continuous, run_continuous_batch, run_static,
                                     run_static_batch, scale_points, StaticTask)
from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig
import numpy as np
import pytest


@pytest.fixture(scope='module')
def arm():
    return KatanaArm()


@pytest.fixture(scope='module')
def learned(arm):
    """AS and DSM after 3000 babbling steps, with snapshots at 1000 and 2000."""
    as_model = AbsoluteStrategy(arm.space, ASConfig(vigilance=0.98))
    dsm = DynamicSensoryMotor(arm.space, DSMConfig(vigilance=0.005))
    babbler = RandomBabbling(arm.space, np.random.default_rng(0))
    theta = arm.mid_posture()
    snapshots = []
    for step in range(3000):
        if step in (1000, 2000):
            snapshots.append((AbsoluteStrategy.from_state_dict(as_model.state_dict()),
                              DynamicSensoryMotor.from_state_dict(dsm.state_dict())))
        command = babbler.command(theta)
        x = arm.forward(theta)
        as_model.learn(theta, command, x)
        dsm.learn(theta, command, x)
        theta = arm.step(theta, command)
    snapshots.append((as_model, dsm))
    return snapshots


@pytest.fixture(scope='module')
def short_task(arm):
    return make_continuous_task(arm, np.random.default_rng(5), n_iterations=400, n_stops=10)


def test_continuous_task_has_exactly_120_stops_all_reachable_with_and_without_tool(arm):
    tool = arm.with_tool(DEFAULT_TOOL_LENGTH_M)
    scale = tool.reach_m / arm.reach_m

    def reachable_with_tool(point):
        return tool.inverse(scale_points(point, scale, SHOULDER_M), n_orientations=240)[1]
    task = make_continuous_task(arm, np.random.default_rng(1), accept=reachable_with_tool)
    assert task.n_iterations == 5000 and task.n_stops == 120
    # Each stop holds the target still from its start to its end, and the stops tile
    # the sequence evenly: cycles of 41 or 42 iterations, half of each held.
    for s, e in zip(task.stop_start, task.stop_end):
        assert np.all(task.targets[s:e + 1] == task.targets[e])
    cycles = np.diff(np.concatenate([[-1], task.stop_end]))
    assert set(cycles.tolist()) <= {41, 42}
    holds = task.stop_end - task.stop_start + 1
    assert np.all((holds >= 20) & (holds <= 22))
    # Reachable: the exploring arm's own posture is on every stop, and with the tool
    # inverse kinematics finds a posture within the limits for every scaled stop.
    np.testing.assert_allclose(arm.forward(task.stop_postures), task.stop_targets, atol=1e-12)
    scaled = task.scaled(scale, SHOULDER_M)
    postures, ok = tool.inverse(scaled.stop_targets)
    assert ok.all()
    np.testing.assert_allclose(tool.forward(postures), scaled.stop_targets, atol=1e-9)
    # The targets move: the exploration is not stuck.
    assert len(np.unique(task.stop_targets.round(4), axis=0)) > 100


def test_continuous_task_starts_at_the_hand_and_moves_at_the_arms_speed(arm):
    task = make_continuous_task(arm, np.random.default_rng(2), n_iterations=600, n_stops=12)
    start = arm.forward(task.start_posture)
    speed = np.linalg.norm(np.diff(np.vstack([start, task.targets]), axis=0), axis=1)
    # One step of 0.01 rad on all four joints moves the hand at most 4 x 0.01 x reach.
    assert speed.max() <= 4 * 0.01 * arm.reach_m
    assert speed[0] > 0.0


def test_refused_exploration_steps_are_not_taken(arm):
    def low_enough(point):
        return point[2] < 0.75
    task = make_continuous_task(arm, np.random.default_rng(3), n_iterations=1000,
                                n_stops=20, accept=low_enough)
    assert np.all(task.targets[:, 2] < 0.75)


def test_static_task_targets_come_from_postures_within_the_limits(arm):
    task = make_static_task(arm, np.random.default_rng(4))
    assert task.n_targets == 200 and task.max_steps == 300
    assert np.all(task.postures >= arm.space.joint_low)
    assert np.all(task.postures <= arm.space.joint_high)
    np.testing.assert_allclose(arm.forward(task.postures), task.targets, atol=SAME_M)
    tool = arm.with_tool(DEFAULT_TOOL_LENGTH_M)
    np.testing.assert_allclose(task.for_body(tool).targets, tool.forward(task.postures),
                               atol=SAME_M)


#: What two runs of the same commands may differ by, in metres (a picometre): a matrix
#: product over a batch sums in another order than over one arm, and which order a CPU's
#: BLAS kernel takes differs from machine to machine, so a distance that should be 0 is
#: 0 on one and 1e-16 on another. A relative tolerance alone cannot hold a 0.
SAME_M = 1e-12


def same(a, b):
    # The same commands give the same trajectories, to the last bits of each distance.
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=SAME_M)


@pytest.mark.parametrize('dsm_config', [
    {}, {'select': 'exhaustive'}, {'respect_limits': True},
    {'interpolation': 'local_linear', 'select': 'exhaustive', 'magnitude': 'adaptive'},
    {'interpolation': 'local_linear', 'neighbours': 5, 'bandwidth': 0.7},
    {'support_radius': 0.03}, {'select': 'exhaustive', 'support_radius': 0.03},
    {'interpolation': 'local_linear', 'select': 'exhaustive', 'magnitude': 'adaptive',
     'respect_limits': True, 'support_radius': 0.03},
    {'posture_weight': 0.05}, {'select': 'exhaustive', 'posture_weight': 0.05},
    {'interpolation': 'local_linear', 'select': 'exhaustive', 'magnitude': 'adaptive',
     'respect_limits': True, 'posture_weight': 0.1, 'recover_beyond': 0.04,
     'recover_within': 0.02},
    {'recover_beyond': 0.04, 'recover_within': 0.02}])
def test_batched_runs_give_exactly_the_models_own_errors(arm, learned, short_task, dsm_config):
    as_model, dsm = learned[-1]
    dsm = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
    dsm.config = DSMConfig(**{'vigilance': 0.005, **dsm_config})
    for model, policy in ((as_model, ASBatch([as_model])), (dsm, DSMBatch([dsm], k=4))):
        own = run_continuous(model, arm, short_task)
        batched = run_continuous_batch(policy, arm, short_task)[0]
        same(own, batched)


@pytest.mark.parametrize('select', ['jointwise', 'exhaustive'])
def test_a_dsm_with_a_support_radius_stays_within_it_and_one_without_leaves(
        arm, learned, select):
    dsm = learned[-1][1]
    tree = support_tree(dsm.layers)
    task = make_static_task(arm, np.random.default_rng(4), n_targets=12)
    farthest = {}
    for radius in (0.0, 0.05):
        model = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
        model.config = DSMConfig(vigilance=0.005, select=select, support_radius=radius)
        far = 0.0
        for target in task.targets:
            theta = arm.mid_posture()  # within the support: the babbling started there
            for _ in range(150):
                theta = arm.step(theta, model.act(theta, arm.forward(theta), target))
                far = max(far, float(nearest_l1(tree, arm.space.normalise_joints(theta))))
        farthest[radius] = far
    assert farthest[0.0] > 0.2
    # Jointwise, each joint's move is checked alone and the others' steps add to it.
    slack = 0.0 if select == 'exhaustive' else float(np.sum(arm.space.step_normalised))
    assert farthest[0.05] <= 0.05 + slack + 1e-9


def _path_distances(model, arm, targets, steps=150):
    """Reach each target from the mid posture; return the distance to the prototypes."""
    tree = support_tree(model.layers)
    far, errors = [], []
    for target in targets:
        model.reset()
        theta = arm.mid_posture()
        for _ in range(steps):
            theta = arm.step(theta, model.act(theta, arm.forward(theta), target))
            far.append(float(nearest_l1(tree, arm.space.normalise_joints(theta))))
        errors.append(float(np.linalg.norm(arm.forward(theta) - target)))
    return np.array(far), np.array(errors)


def test_a_posture_weight_keeps_the_path_among_known_postures(arm, learned):
    dsm = learned[-1][1]
    task = make_static_task(arm, np.random.default_rng(4), n_targets=12)
    far = {}
    for weight in (0.0, 1.0):
        model = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
        model.config = DSMConfig(vigilance=0.005, select='exhaustive', posture_weight=weight)
        far[weight], _ = _path_distances(model, arm, task.targets)
    assert far[0.0].mean() > 0.2
    assert far[1.0].mean() < 0.5 * far[0.0].mean()


def test_a_dsm_beyond_its_support_heads_back_and_reaches_again_once_within(arm, learned):
    dsm = learned[-1][1]
    tree = support_tree(dsm.layers)
    model = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
    model.config = DSMConfig(vigilance=0.005, select='exhaustive', recover_beyond=0.3,
                             recover_within=0.1)
    # A corner of the joint space no babbling of 3000 steps from the middle reached.
    theta = arm.clamp(np.array(arm.space.joint_low) + 0.05)
    start = float(nearest_l1(tree, arm.space.normalise_joints(theta)))
    assert start > 0.3
    target = arm.forward(arm.mid_posture())
    distances = [start]
    for _ in range(400):
        command = model.act(theta, arm.forward(theta), target)
        if not model.recovering:
            break
        theta = arm.step(theta, command)
        distances.append(float(nearest_l1(tree, arm.space.normalise_joints(theta))))
    distances = np.array(distances)
    # Every step of the way back came nearer the prototypes, until within 0.1; then it
    # reaches again.
    assert not model.recovering
    assert np.all(np.diff(distances) < 0.0)
    assert distances[-1] < 0.1 <= distances[-2]
    model.recovering = True
    model.reset()
    assert not model.recovering


def test_bad_recovery_bounds_are_refused_naming_the_key():
    from katana_sm.core.config import ConfigError
    with pytest.raises(ConfigError) as err:
        DSMConfig(recover_beyond=0.3, recover_within=0.3)
    assert err.value.key == 'recover_within'
    with pytest.raises(ConfigError) as err:
        DSMConfig(posture_weight=-0.1)
    assert err.value.key == 'posture_weight'


def test_batched_snapshots_each_act_as_their_own_model(arm, learned, short_task):
    as_models = [s[0] for s in learned]
    dsm_models = [s[1] for s in learned]
    assert len({m.n_neurons for m in dsm_models}) == 3
    for models, policy in ((as_models, batch_policy(as_models)),
                           (dsm_models, batch_policy(dsm_models))):
        batched = run_continuous_batch(policy, arm, short_task)
        for model, row in zip(models, batched):
            same(row, run_continuous(model, arm, short_task))


def test_static_batch_matches_target_by_target_runs(arm, learned):
    _, dsm = learned[-1]
    task = make_static_task(arm, np.random.default_rng(6), n_targets=6, max_steps=60)
    arms = np.zeros(task.n_targets, dtype=int)
    batched = run_static_batch(DSMBatch([dsm], arms), arm, task)
    same(batched, run_static(dsm, arm, task))
    # With recovery an arm has a state: the batch may not read a cycle off its postures.
    recovering = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
    recovering.config = DSMConfig(vigilance=0.005, recover_beyond=0.04, recover_within=0.02,
                                  posture_weight=0.05)
    policy = DSMBatch([recovering], arms)
    assert not policy.stateless
    same(run_static_batch(policy, arm, task), run_static(recovering, arm, task))
    oracle = Oracle(arm)
    same(run_static_batch(OracleBatch(oracle, 6), arm, task), run_static(oracle, arm, task))


def test_fitted_laws_of_the_batch_equal_the_models_own_at_every_snapshot(arm, learned):
    # local_linear: the batch's cached neighbour lists must give the model's own fit.
    models = []
    for _, dsm in learned:
        model = DynamicSensoryMotor.from_state_dict(dsm.state_dict())
        model.config = DSMConfig(vigilance=0.005, interpolation='local_linear')
        models.append(model)
    policy = DSMBatch(models, np.repeat(np.arange(3), 40))
    rng = np.random.default_rng(8)
    theta = arm.clamp(arm.mid_posture() + rng.normal(0.0, 0.4, (120, arm.n_joints)))
    for _ in range(3):
        moves = policy._fitted_moves(np.arange(120), arm.space.normalise_joints(theta))
        for j in range(0, 120, 7):
            own = models[j // 40].laws_at(arm.space.normalise_joints(theta[j]))
            np.testing.assert_allclose(moves[j], own * arm.space.sensor_scale, rtol=1e-12,
                                       atol=1e-15)
        theta = arm.step(theta, rng.integers(-1, 2, theta.shape))
    assert policy.searches < 3 * 120 * arm.n_joints  # most steps reuse the lists


def test_nearest_inverse_batch_acts_as_the_model_and_reaches_remembered_hands(arm, learned):
    reference = NearestInverse(arm.space)
    babbler = RandomBabbling(arm.space, np.random.default_rng(3))
    theta = arm.mid_posture()
    visited = []
    for _ in range(2000):
        command = babbler.command(theta)
        reference.learn(theta, command, arm.forward(theta))
        visited.append(theta)
        theta = arm.step(theta, command)
    # Targets at remembered hands: it goes to their postures and ends on them.
    postures = np.array(visited[::400])
    task = StaticTask(arm.forward(postures), postures, arm.mid_posture(), 300)
    errors = run_static_batch(batch_policy([reference], np.zeros(5, dtype=int)), arm, task)
    assert np.all(errors < 1e-9)
    same(errors, run_static(reference, arm, task))
    other = make_static_task(arm, np.random.default_rng(4), n_targets=6, max_steps=80)
    same(run_static_batch(NNBatch([reference], np.zeros(6, dtype=int)), arm, other),
         run_static(reference, arm, other))


def test_rl_batch_arms_draw_and_adapt_as_separate_models(arm, short_task):
    config = RLConfig()
    models = [ReinforcementStrategy(arm.space, config, np.random.default_rng(9 + i))
              for i in range(3)]
    policy = RLBatch(arm.space, config, [np.random.default_rng(9 + i) for i in range(3)])
    batched = run_continuous_batch(policy, arm, short_task)
    for model, row in zip(models, batched):
        same(row, run_continuous(model, arm, short_task))


def test_evaluation_leaves_the_models_unchanged(arm, learned, short_task):
    as_model, dsm = learned[-1]
    before = {k: v.copy() for k, v in dsm.state_dict().items()}
    run_continuous_batch(DSMBatch([dsm]), arm, short_task)
    run_continuous(dsm, arm, short_task)
    after = dsm.state_dict()
    assert before.keys() == after.keys()
    for key in before:
        assert np.array_equal(before[key], after[key]), key


def test_loop_policy_serves_any_model(arm, short_task):
    oracle = Oracle(arm)
    same(run_continuous_batch(LoopPolicy([oracle]), arm, short_task),
         run_continuous_batch(OracleBatch(oracle, 1), arm, short_task))
