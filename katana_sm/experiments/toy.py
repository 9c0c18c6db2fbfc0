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
The 1-DOF experiment of the paper (figures 4a, 4b, 4c and 5).

One toy arm is babbled by sweeps between its limits; AS and DSM learn from the
same samples. We record the real position, the position each model encodes
(AS: its winner's prototype; DSM: its integrated prediction), the neuron counts,
and DSM's learned derivative law after each recruitment. Then the neuron counts
are measured across thresholds (and DSM's across LMS rates), and every model
reaches random targets with learning off, beside a random walk.
"""

import dataclasses
import typing

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.config import check_choice, check_range, ConfigError, override
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig
from katana_sm.core.toy import SweepBabbling, ToyArm
import numpy as np


@dataclasses.dataclass(frozen=True)
class ToyBodyConfig:
    """
    The toy body and its babbling.

    :param law: ``piecewise`` (continuous, slopes 0.5 and 1.5) or ``literal``.
    :param step: joint step per command (the paper's delta).
    :param sweeps: passes between the limits (one pass is 0 -> 1 or 1 -> 0).
    :param dwell: commands pushed into a limit before the sweep turns back.
    """

    law: str = 'piecewise'
    step: float = 0.01
    sweeps: int = 4
    dwell: int = 0

    def __post_init__(self):
        check_choice('law', self.law, ('piecewise', 'literal'))
        check_range('step', self.step, 0.0, 0.5, low_open=True)
        check_range('sweeps', self.sweeps, 1, 10_000)
        check_range('dwell', self.dwell, 0, 10_000)


@dataclasses.dataclass(frozen=True)
class ToyReachConfig:
    """
    The 1-DOF reaching test (learning off).

    :param targets: number of random targets, uniform in [margin, 1 - margin].
    :param margin: keeps targets off the field's ends.
    :param max_steps: steps per target, from the mid posture.
    """

    targets: int = 50
    margin: float = 0.02
    max_steps: int = 200

    def __post_init__(self):
        check_range('targets', self.targets, 1, 100_000)
        check_range('margin', self.margin, 0.0, 0.5, high_open=True)
        check_range('max_steps', self.max_steps, 1, 1_000_000)


@dataclasses.dataclass(frozen=True)
class ToySweepConfig:
    """
    Which thresholds and rates the neuron-count sweep visits.

    :param thresholds: DSM vigilance values; AS uses granularity ``1 - vigilance``
        over the same values.
    :param lms_rates: DSM LMS rates between recruitments.
    """

    thresholds: typing.Tuple[float, ...] = (0.05, 0.1, 0.15, 0.2)
    lms_rates: typing.Tuple[float, ...] = (0.0, 0.1, 0.5)

    def __post_init__(self):
        for name in ('thresholds', 'lms_rates'):
            values = getattr(self, name)
            check_range(name, len(values), 1, 1000)
            for v in values:
                check_range(name, v, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class ToyExperimentConfig:
    """All parameters of the 1-DOF experiment; dotted names work with ``--set``."""

    seed: int = 0
    toy: ToyBodyConfig = dataclasses.field(default_factory=ToyBodyConfig)
    as_: ASConfig = dataclasses.field(default_factory=ASConfig)
    dsm: DSMConfig = dataclasses.field(default_factory=DSMConfig)
    rl: RLConfig = dataclasses.field(default_factory=RLConfig)
    reach: ToyReachConfig = dataclasses.field(default_factory=ToyReachConfig)
    sweep: ToySweepConfig = dataclasses.field(default_factory=ToySweepConfig)

    def __post_init__(self):
        check_range('seed', self.seed, 0, 2 ** 63 - 1)


def make_config(overrides=None, profile=None):
    """
    Return the configuration with dotted-name ``overrides`` applied.

    :param profile: must be None: profiles are for the Katana experiment.
    :raises ConfigError: naming the key that is wrong.
    """
    if profile is not None:
        raise ConfigError('profile', 'profiles are for the Katana experiment; the 1-DOF '
                          'experiment takes --set')
    return override(ToyExperimentConfig(), overrides or {})


def babble(config, record=True):
    """
    Babble the toy arm by sweeps with AS and DSM learning from the same samples.

    :param config: a :class:`ToyExperimentConfig`.
    :param record: keep the per-step trace and DSM's law after each recruitment.
    :return: dict with the models and, if ``record``, the trace arrays.
    """
    body = ToyArm(config.toy.law, config.toy.step)
    babbling = SweepBabbling(body, config.toy.dwell)
    as_model = AbsoluteStrategy(body.space, config.as_)
    dsm = DynamicSensoryMotor(body.space, config.dsm)
    grid = np.linspace(0.0, 1.0, 201)[:, None]
    trace = {k: [] for k in ('t', 'theta', 'x', 'command', 'as_encoded', 'dsm_predicted',
                             'as_neurons', 'dsm_neurons')}
    laws = []
    recruitments = []
    theta = np.array(body.space.joint_low)  # the sweep starts at the lower limit
    t = 0
    while babbling.sweeps < config.toy.sweeps:
        x = body.forward(theta)
        command = babbling.command(theta)
        as_model.learn(theta, command, x)
        dsm.learn(theta, command, x)
        if dsm.last_recruited:
            recruitments.append({'t': t, 'theta': float(theta[0]), 'x': float(x[0])})
            if record:
                laws.append(dsm.law_at(grid, 0)[:, 0] / body.space.step)
        if record:
            trace['t'].append(t)
            trace['theta'].append(float(theta[0]))
            trace['x'].append(float(x[0]))
            trace['command'].append(float(command[0]))
            trace['as_encoded'].append(float(as_model.encoded(x)[0]))
            trace['dsm_predicted'].append(float(dsm.predicted_position[0]))
            trace['as_neurons'].append(as_model.n_neurons)
            trace['dsm_neurons'].append(dsm.n_neurons)
        theta = body.step(theta, command)
        t += 1
    out = {'body': body, 'AS': as_model, 'DSM': dsm, 'steps': t, 'recruitments': recruitments}
    if record:
        out['trace'] = {k: np.asarray(v) for k, v in trace.items()}
        out['law_grid'] = grid[:, 0]
        out['laws'] = np.asarray(laws)
    return out


def neuron_counts(config):
    """
    Count recruited neurons across thresholds and DSM LMS rates.

    :return: dict ``{'AS': {granularity: n}, 'DSM': {vigilance: n},
        'DSM_lms': {rate: n}}``.
    """
    counts = {'AS': {}, 'DSM': {}, 'DSM_lms': {}}
    for value in config.sweep.thresholds:
        cfg = dataclasses.replace(
            config, as_=dataclasses.replace(config.as_, vigilance=1.0 - value),
            dsm=dataclasses.replace(config.dsm, vigilance=max(value, 1e-9)))
        run = babble(cfg, record=False)
        counts['AS'][value] = run['AS'].n_neurons
        counts['DSM'][value] = run['DSM'].n_neurons
    for rate in config.sweep.lms_rates:
        cfg = dataclasses.replace(config, dsm=dataclasses.replace(config.dsm, lms_rate=rate))
        counts['DSM_lms'][rate] = babble(cfg, record=False)['DSM'].n_neurons
    return counts


class RandomWalk:
    """A policy of uniform random commands in {-1, 0, +1}: the floor RL must beat."""

    name = 'random walk'

    def __init__(self, n_joints, rng):
        self.n_joints = n_joints
        self.rng = rng

    def reset(self):
        """Nothing to forget."""

    def act(self, theta, x_hand, x_target):
        return self.rng.integers(-1, 2, self.n_joints).astype(float)


def reach_errors(model, body, targets, max_steps):
    """
    Reach each target from the mid posture with learning off.

    :return: final absolute errors (world units), shape ``(len(targets),)``.
    """
    errors = np.empty(len(targets))
    for j, target in enumerate(targets):
        model.reset()
        theta = body.mid_posture()
        for _ in range(max_steps):
            theta = body.step(theta, model.act(theta, body.forward(theta), target))
        errors[j] = float(np.linalg.norm(body.forward(theta) - target))
    return errors


def run(config, progress=None):
    """
    Run the whole 1-DOF experiment.

    :param config: a :class:`ToyExperimentConfig`.
    :param progress: optional callable ``progress(stage_name)`` called as stages end.
    :return: dict of results (see :func:`summary` for the reported part).
    """
    tick = progress or (lambda _: None)
    result = babble(config)
    tick('babbling')
    result['counts'] = neuron_counts(config)
    tick('threshold sweep')
    rng = np.random.default_rng(config.seed)
    body = result['body']
    margin = config.reach.margin
    targets = rng.uniform(margin, 1.0 - margin, (config.reach.targets, 1))
    policies = {
        'AS': result['AS'],
        'DSM': result['DSM'],
        'RL': ReinforcementStrategy(body.space, config.rl, rng=np.random.default_rng(
            [config.seed, 1])),
        'random walk': RandomWalk(1, np.random.default_rng([config.seed, 2])),
    }
    result['reach'] = {name: reach_errors(p, body, targets, config.reach.max_steps)
                       for name, p in policies.items()}
    result['targets'] = targets[:, 0]
    tick('reaching')
    return result


def learned_slopes(result):
    """Return DSM's median learned slope on each half of the joint range (low, high)."""
    dsm, body = result['DSM'], result['body']
    grid = np.linspace(0.0, 1.0, 201)[:, None]
    slope = dsm.law_at(grid, 0)[:, 0] / body.space.step
    low = slope[(grid[:, 0] > 0.05) & (grid[:, 0] < 0.45)]
    high = slope[(grid[:, 0] > 0.55) & (grid[:, 0] < 0.95)]
    return [float(np.median(low)), float(np.median(high))]


def summary(result, config):
    """Return the JSON-ready summary of a run."""
    first = result['recruitments'][0] if result['recruitments'] else None
    counts = result['counts']
    trace = result.get('trace')
    first_sweep_steps = int(round(1.0 / config.toy.step)) + config.toy.dwell + 1
    as_last = None
    if trace is not None:
        grew = np.flatnonzero(np.diff(np.concatenate([[0], trace['as_neurons']])) > 0)
        as_last = int(trace['t'][grew[-1]]) if grew.size else None

    def stats(errors):
        return {'mean': float(np.mean(errors)), 'median': float(np.median(errors)),
                'p90': float(np.percentile(errors, 90))}

    return {
        'experiment': 'toy',
        'seed': config.seed,
        'babbling_steps': result['steps'],
        'models': {
            'AS': {
                'neurons': result['AS'].n_neurons,
                'last_recruit_step': as_last,
                'first_sweep_steps': first_sweep_steps,
                'neurons_by_granularity': {str(k): v for k, v in counts['AS'].items()},
                'reach_error': stats(result['reach']['AS']),
            },
            'DSM': {
                'neurons': result['DSM'].n_neurons,
                'first_recruit_x': None if first is None else first['x'],
                'first_recruit_theta': None if first is None else first['theta'],
                'recruitments': result['recruitments'],
                'slopes': learned_slopes(result),
                'neurons_by_vigilance': {str(k): v for k, v in counts['DSM'].items()},
                'neurons_by_lms_rate': {str(k): v for k, v in counts['DSM_lms'].items()},
                'reach_error': stats(result['reach']['DSM']),
            },
            'RL': {
                'reach_error': stats(result['reach']['RL']),
                'random_walk_error': stats(result['reach']['random walk']),
            },
        },
    }


def reproduce(out_dir, overrides=None, progress=True):
    """
    Run the 1-DOF experiment and write figures, CSV data and summaries to ``out_dir``.

    :param overrides: dotted-name overrides (``{'dsm.vigilance': '0.05', 'seed': '3'}``).
    :param progress: show a progress bar on stderr.
    :return: ``(summary dict, list of written paths)``.
    """
    import os

    from katana_sm.experiments import toy_outputs
    from tqdm import tqdm

    config = make_config(overrides)
    os.makedirs(out_dir, exist_ok=True)
    with tqdm(total=4, desc='toy experiment', disable=not progress, leave=False) as bar:
        def tick(stage):
            bar.set_postfix_str(stage)
            bar.update(1)
        result = run(config, progress=tick)
        report = summary(result, config)
        paths = toy_outputs.write_figures(result, out_dir)
        paths += toy_outputs.write_data(result, out_dir)
        paths += toy_outputs.write_summary(report, out_dir)
        tick('outputs')
    return report, paths
