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
The checks every strategy of the list passes (scikit-learn's ``check_estimator`` idea).

Each test runs once per strategy of :data:`katana_sm.core.strategies.STRATEGIES`, so a
strategy added to the list is checked on arrival: it learns from babbling (or says it
does not), it acts within its command range, its ``state_dict`` round trip gives the
same model, its batched policy acts as its own ``act``, it is deterministic, its seeding
gives the harness's and the controller's trials the same numbers, and it has its place
in the harness, the figures, the graph, the launch files, ``setup.py`` and the
controller node.
"""

import dataclasses
import os

from katana_sm import graphs
from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.config import ConfigError
from katana_sm.core.defaults import ArmConfig
from katana_sm.core.reaching import (LoopPolicy, make_continuous_task, make_static_task,
                                     run_continuous_batch, run_static_batch, StaticTask)
from katana_sm.core.strategies import by_executable, by_group, by_namespace, STRATEGIES
from katana_sm.core.strategies import strategy as named
from katana_sm.experiments import katana, katana_results, plotting
import numpy as np
import pytest

IDS = [s.name for s in STRATEGIES]
ARM = ArmConfig().body()
#: Babbling steps before the first snapshot and between the two.
STEPS = (500, 300)


def babble(model, steps, seed=0, theta=None):
    """Feed ``model`` ``steps`` of random babbling of the Katana; return the last posture."""
    explorer = RandomBabbling(ARM.space, np.random.default_rng(seed))
    theta = ARM.mid_posture() if theta is None else theta
    for _ in range(steps):
        command = explorer.command(theta)
        model.learn(theta, command, ARM.forward(theta))
        theta = ARM.step(theta, command)
    return theta


def fresh(strategy, seed=0):
    """Return a model of ``strategy`` on the Katana, with its Katana defaults."""
    return strategy.build(ARM.space, strategy.defaults(), np.random.default_rng(seed))


def copy(model):
    """Return a copy of ``model``, its generator (if it has one) where the model's is."""
    strategy = named(model.name)
    return type(model).from_state_dict(model.state_dict(), **strategy.model_kwargs(
        np.random.default_rng(0) if strategy.generator else None))


def snapshots(strategy):
    """Return two models as the harness evaluates them: learned snapshots, or fresh ones."""
    if not strategy.learns:
        return [fresh(strategy, seed) for seed in (1, 2)]
    model = fresh(strategy)
    theta = babble(model, STEPS[0])
    first = copy(model)
    babble(model, STEPS[1], seed=1, theta=theta)
    return [first, copy(model)]


def states_equal(a, b):
    a, b = a.state_dict(), b.state_dict()
    return sorted(a) == sorted(b) and all(np.array_equal(a[k], b[k]) for k in a)


def targets(n=12, seed=3):
    postures = np.random.default_rng(seed).uniform(ARM.space.joint_low, ARM.space.joint_high,
                                                   (n, ARM.n_joints))
    return ARM.forward(postures)


@pytest.fixture(params=STRATEGIES, ids=IDS)
def strategy(request):
    return request.param


def test_it_is_declared_whole_and_found_by_every_key(strategy):
    assert strategy.model_class.name == strategy.name
    assert isinstance(strategy.defaults(), strategy.config_class)
    assert named(strategy.name) is by_group(strategy.group) is by_executable(
        strategy.executable) is by_namespace(strategy.namespace) is strategy
    assert strategy.label and strategy.colour and strategy.title


def test_it_learns_from_babbling_or_learns_nothing(strategy):
    model = fresh(strategy)
    before = copy(model)
    babble(model, STEPS[0])
    if strategy.learns:
        assert model.n_neurons > 0
        assert not states_equal(model, before)
    else:
        assert model.n_neurons == 0
        assert states_equal(model, before)


def test_it_acts_with_one_command_per_joint_within_its_range(strategy):
    model = fresh(strategy)
    theta = babble(model, STEPS[0])
    for target in targets():
        command = np.asarray(model.act(theta, ARM.forward(theta), target))
        assert command.shape == (ARM.n_joints,)
        assert np.all(np.isfinite(command)) and np.all(np.abs(command) <= 1.0)
        theta = ARM.step(theta, command)


def assert_act_alike(model, other, theta):
    """Reach every target from ``theta`` with ``model``; ``other`` must command the same."""
    for target in targets():
        hand = ARM.forward(theta)
        command = model.act(theta, hand, target)
        np.testing.assert_array_equal(command, other.act(theta, hand, target))
        theta = ARM.step(theta, command)


def test_its_state_dict_round_trip_gives_the_same_model_acting_the_same(strategy):
    model = fresh(strategy)
    theta = babble(model, STEPS[0])
    restored = type(model).from_state_dict(model.state_dict(),
                                           **strategy.model_kwargs(np.random.default_rng(9)))
    assert states_equal(model, restored)
    assert restored.n_neurons == model.n_neurons
    assert_act_alike(model, restored, theta)


def test_it_is_deterministic_for_a_seed(strategy):
    runs = []
    for _ in range(2):
        model = fresh(strategy, seed=4)
        theta = babble(model, STEPS[0], seed=5)
        commands = [model.act(theta, ARM.forward(theta), target) for target in targets()]
        runs.append((model, np.array(commands)))
    assert states_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_its_batched_policy_on_the_continuous_task_acts_as_its_models(strategy):
    models = snapshots(strategy)
    task = make_continuous_task(ARM, np.random.default_rng(7), n_iterations=160, n_stops=4)
    # Copies first: a batch draws from its models' own generators.
    singles = [copy(m) for m in models]
    batched = run_continuous_batch(strategy.batch(models), ARM, task)
    one_by_one = np.stack([run_continuous_batch(LoopPolicy([m]), ARM, task)[0]
                           for m in singles])
    # Each arm makes the same commands, so the hands are the same: only rounding apart.
    np.testing.assert_allclose(batched, one_by_one, rtol=0, atol=1e-12)


def test_its_batched_policy_on_the_static_task_acts_as_its_models(strategy):
    models = snapshots(strategy)
    task = make_static_task(ARM, np.random.default_rng(8), n_targets=5, max_steps=60)
    if strategy.generator or strategy.trial_generator is not None:
        # A snapshot's arms share its generator and draw in turn: one target each, so
        # that what an arm draws is what its model alone would.
        arms, keep = np.arange(len(models)), np.arange(len(models))
    else:
        arms = np.repeat(np.arange(len(models)), task.n_targets)
        keep = np.tile(np.arange(task.n_targets), len(models))
    tiled = StaticTask(task.targets[keep], task.postures[keep], task.start_posture,
                       task.max_steps)
    loop = LoopPolicy([copy(models[a]) for a in arms])
    batched = run_static_batch(strategy.batch(models, arms), ARM, tiled)
    np.testing.assert_allclose(batched, run_static_batch(loop, ARM, tiled), rtol=0,
                               atol=1e-12)


def test_its_trials_draw_in_the_controller_what_the_harness_draws(strategy):
    seed, step, tool = 3, 1200, True
    harness = katana._fresh_models(katana.KatanaExperimentConfig(), ARM, strategy.name,
                                   [(step, tool)], seed)[0] if not strategy.learns else None
    model = fresh(strategy, seed=11)
    seeded = strategy.seed_trial(model, seed, step, tool)
    assert seeded == (strategy.trial_generator is not None)
    if harness is None or not seeded:
        return
    assert_act_alike(model, harness, ARM.mid_posture())


def test_it_has_its_place_in_the_harness_its_summaries_and_its_figures(strategy):
    config = katana.KatanaExperimentConfig()
    assert strategy.config_of(config) == strategy.defaults()
    assert strategy.group in katana.harness_groups()
    assert strategy.name in katana_results.MODELS and strategy.name in katana.POOL_ORDER
    assert (strategy.name in katana_results.LEARNERS) == strategy.learns
    assert plotting.COLOURS[strategy.name] == strategy.colour
    assert plotting.LABELS[strategy.name] == strategy.label
    first = dataclasses.fields(strategy.config_class)[0].name
    with pytest.raises(ConfigError, match=f"'{strategy.group}.{first}'"):
        katana.make_config({f'{strategy.group}.{first}': 'not a value'})


def test_it_has_an_arm_in_every_simulated_graph_and_a_controller_on_the_hardware(strategy):
    module = graphs.controller_module(strategy)
    for name in ('paper', 'demo', 'vision'):
        specs = graphs.graph(name)
        assert any(s.module == module and s.namespace == strategy.namespace for s in specs)
        assert any(s.module == 'katana_sm.nodes.arm_sim' and s.namespace == strategy.namespace
                   for s in specs)
    (spec,) = [s for s in graphs.graph('hardware', arguments={'model': strategy.group})
               if s.module == module]
    assert spec.executable == strategy.executable and spec.namespace == strategy.namespace


def test_its_controller_is_a_console_script_of_the_one_controller_module(strategy):
    from test_package import console_scripts
    scripts = dict(tuple(p.strip() for p in entry.split('=')) for entry in console_scripts())
    assert scripts.get(strategy.executable) == graphs.controller_module(strategy), (
        f"setup.py's console_scripts needs '{strategy.executable} = "
        f"{graphs.controller_module(strategy)}'")
    from katana_sm.nodes import controller
    node_class = controller.controller_class(strategy)
    assert issubclass(node_class, controller.ControllerNode)
    assert callable(getattr(controller, strategy.executable))


def test_it_has_a_section_in_the_strategies_page_naming_every_parameter(strategy):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = os.path.join(root, 'docs', 'strategies.md')
    with open(path, encoding='utf-8') as stream:
        page = stream.read()
    sections = page.split('\n## ')
    mine = [s for s in sections if s.startswith(f'{strategy.name}: ')]
    assert len(mine) == 1, f'docs/strategies.md needs one section "## {strategy.name}: ..."'
    # A field named after a keyword (as_) is the parameter without the underscore.
    names = [f.name.rstrip('_') for f in dataclasses.fields(strategy.config_class)]
    missing = [f'{strategy.group}.{name}' for name in names
               if f'`{strategy.group}.{name}`' not in mine[0]]
    assert missing == [], f'docs/strategies.md does not describe {missing}'


@pytest.mark.parametrize('strategy', [s for s in STRATEGIES if s.learned_points],
                         ids=[s.name for s in STRATEGIES if s.learned_points])
def test_what_a_strategy_shows_it_learned_is_where_the_hand_has_been(strategy):
    model = fresh(strategy)
    explorer = RandomBabbling(ARM.space, np.random.default_rng(0))
    theta, hands = ARM.mid_posture(), []
    for _ in range(300):
        command = explorer.command(theta)
        hands.append(ARM.forward(theta))
        model.learn(theta, command, hands[-1])
        theta = ARM.step(theta, command)
    layers = strategy.learned_points(model, ARM)
    assert layers and sum(len(points) for _, points in layers) == model.n_neurons
    labels = [label for label, _ in layers]
    assert len(set(labels)) == len(labels) and all(' ' not in label for label in labels)
    hands = np.array(hands)
    for label, points in layers:
        assert points.ndim == 2 and points.shape[1] == 3 and len(points), label
        # In metres in the base frame: each is a hand position babbling went through
        # (a category is recruited at one, a prototype at a posture the arm took).
        nearest = np.linalg.norm(points[:, None] - hands[None], axis=2).min(axis=1)
        assert nearest.max() < 1e-9, (label, nearest.max())
