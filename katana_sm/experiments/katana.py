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
The 4-DOF Katana experiment of the paper (figures 7a, 7b, 8a, 8b), over several seeds.

One arm per strategy (:data:`katana_sm.core.strategies.STRATEGIES`: AS, DSM and RL),
all driven by the same random motor babbling; the strategies that learn from it
(AS, DSM) do, RL does not (it adapts within a trial only). Since the arms start
from the same posture and get the same commands, they stay identical: one
simulated arm feeds every learner. Every ``eval.every`` babbling steps each
model reaches with learning off, on the fixed continuous task of the paper
(``eval.protocol=continuous``) or on the static one (``static``); the oracle
(DSM's action selection with the true Jacobian) reaches beside them. After
``tool.at_step`` steps the tool is added to the arm (its last segment grows by
``tool.length``), the continuous targets are scaled about the shoulder so they
stay reachable, and babbling, learning and evaluation go on.

Evaluations do not change the models, so they run on snapshots taken during
the babbling, all snapshots of one body in one vectorised loop
(:mod:`katana_sm.core.reaching`); the babbling resumes where it stopped, as if
the arm had come back after each evaluation. Seeds run in parallel processes.
"""

import concurrent.futures
import dataclasses
import multiprocessing
import os
import queue as queue_module
import time

from katana_sm.core.babbling import BabblingConfig, GoalBabbling, RandomBabbling
from katana_sm.core.config import as_dict, check, check_choice, check_range, override
from katana_sm.core.defaults import ArmConfig, SEED, STEPS
from katana_sm.core.nearest_inverse import NearestInverse
from katana_sm.core.oracle import Oracle, OracleConfig
from katana_sm.core.protocol import build_tasks, EvalConfig, evaluates_at, ToolConfig
from katana_sm.core.reaching import (NNBatch, OracleBatch, run_continuous_batch,
                                     run_static_batch, StaticTask)
from katana_sm.core.strategies import STRATEGIES, strategy
# curves and seed_summary are the harness's too (the sweeps and the tests read them here).
from katana_sm.experiments.katana_results import (curves, LEARNERS, MODELS,  # noqa: F401
                                                  REFERENCES, seed_summary)
import numpy as np


@dataclasses.dataclass(frozen=True)
class OracleGroupConfig:
    """
    The oracle beside the models.

    :param follow_dsm: use DSM's ``select``, ``respect_limits`` and ``magnitude`` (so
        the oracle bounds DSM's own action set); otherwise the three below.
    :param select: ``jointwise`` or ``exhaustive``.
    :param respect_limits: never push a joint at a limit further.
    :param magnitude: ``fixed`` or ``adaptive``.
    """

    follow_dsm: bool = True
    select: str = 'jointwise'
    respect_limits: bool = False
    magnitude: str = 'fixed'

    def __post_init__(self):
        OracleConfig(self.select, self.respect_limits, self.magnitude)

    def resolve(self, dsm):
        """Return the :class:`OracleConfig` to use beside DSM's config ``dsm``."""
        if self.follow_dsm:
            return OracleConfig(dsm.select, dsm.respect_limits, dsm.magnitude)
        return OracleConfig(self.select, self.respect_limits, self.magnitude)


@dataclasses.dataclass(frozen=True)
class _ProtocolFields:
    """The fields of :class:`KatanaExperimentConfig` that come before the strategies'."""

    seed: int = SEED
    steps: int = STEPS
    body: str = 'kinematic'
    vision: str = 'truth'
    workers: int = 2
    arm: ArmConfig = dataclasses.field(default_factory=ArmConfig)
    babble: BabblingConfig = dataclasses.field(default_factory=BabblingConfig)
    tool: ToolConfig = dataclasses.field(default_factory=ToolConfig)
    eval: EvalConfig = dataclasses.field(default_factory=EvalConfig)  # noqa: A003

    def __post_init__(self):
        check_range('seed', self.seed, 0, 2 ** 63 - 1)
        check_range('steps', self.steps, 0, 10 ** 9)
        check_choice('body', self.body, ('kinematic', 'pybullet'))
        check('body', self.body == 'kinematic',
              'only the kinematic arm runs in the lock-step experiment; the pybullet world '
              'runs in the node graph')
        check_choice('vision', self.vision, ('truth', 'camera'))
        check('vision', self.vision == 'truth',
              'only the true hand position is available in the lock-step experiment')
        check_range('workers', self.workers, 1, 256)

    @property
    def has_tool(self):
        return self.tool.at_step <= self.steps


#: All parameters of the 4-DOF experiment; dotted names work with ``--set``. The fields
#: are those of :class:`_ProtocolFields`, then one group per strategy (``as``, ``dsm``,
#: ``rl``: its configuration, its Katana defaults), then ``oracle``.
KatanaExperimentConfig = dataclasses.make_dataclass(
    'KatanaExperimentConfig',
    [(s.attribute, s.config_class, dataclasses.field(default_factory=s.defaults))
     for s in STRATEGIES]
    + [('oracle', OracleGroupConfig, dataclasses.field(default_factory=OracleGroupConfig))],
    bases=(_ProtocolFields,), frozen=True,
    namespace={'__module__': __name__, '__doc__': """
    All parameters of the 4-DOF experiment; dotted names work with ``--set``.

    :param seed: base seed; seed ``k`` of a run uses ``seed + k``.
    :param steps: babbling steps in all (before and after the tool).
    :param body: ``kinematic`` (this module's arm; ``pybullet`` is not wired here).
    :param vision: ``truth`` (the hand position as the kinematics give it).
    :param workers: processes running seeds in parallel.
    :param arm: the simulated arm; ``babble``, ``tool``, ``eval``: the protocol.
    :param as_, dsm, rl: each strategy's configuration (one field per strategy of
        :data:`~katana_sm.core.strategies.STRATEGIES`, named by its group).
    :param oracle: the oracle beside them.
    """})


def harness_groups():
    """Return the parameter groups of the experiment (``arm``, ``babble``, ``dsm``, ...)."""
    defaults = KatanaExperimentConfig()
    return tuple(f.name.rstrip('_') for f in dataclasses.fields(defaults)
                 if dataclasses.is_dataclass(getattr(defaults, f.name)))


def make_config(overrides=None, profile=None):
    """
    Return the configuration of a profile with dotted-name ``overrides`` applied.

    :param overrides: e.g. ``{'dsm.vigilance': '0.01'}``, applied last.
    :param profile: a profile name (``config/<name>.yaml``) or params file; None is
        the code's defaults, the paper's profile.
    :raises ConfigError: naming the key (or the profile) that is wrong.
    """
    from katana_sm.profiles import harness_overrides
    values = harness_overrides(profile, harness_groups())
    values.update(overrides or {})
    return override(KatanaExperimentConfig(), values)


# -- one seed -----------------------------------------------------------------------


def _copy(model):
    return type(model).from_state_dict(model.state_dict())


class _Ticker:
    """Report progress to a callback in chunks (cheap enough to call every step)."""

    def __init__(self, callback, chunk=500):
        self.callback, self.chunk, self.pending = callback, chunk, 0

    def __call__(self, n=1):
        if self.callback is None:
            return
        self.pending += n
        if self.pending >= self.chunk:
            self.callback(self.pending)
            self.pending = 0

    def flush(self):
        if self.callback is not None and self.pending:
            self.callback(self.pending)
            self.pending = 0


def _units(config):
    """Progress units of one model's evaluation of one group."""
    ev = config.eval
    return ev.iterations * ev.sequences if ev.protocol == 'continuous' else ev.static_steps


def work_units(config):
    """Return the progress units of one seed (babbling steps + evaluation steps)."""
    n_evals = ((config.steps - config.eval.from_step) // config.eval.every + 1
               + (1 if config.has_tool else 0))
    groups = 2 if config.has_tool else 1
    return config.steps + n_evals + len(MODELS) * groups * _units(config)


def _tile(task, copies):
    """Repeat a static task ``copies`` times (one block of arms per snapshot)."""
    return StaticTask(np.tile(task.targets, (copies, 1)), np.tile(task.postures, (copies, 1)),
                      task.start_posture, task.max_steps)


def _cost(name):
    """Return the declared evaluation cost of a strategy or reference."""
    for item in STRATEGIES + REFERENCES:
        if item.name == name:
            return item.evaluation_cost
    raise KeyError(name)


#: The order in which a group's models go to a pool: the costliest first (DSM's batched
#: local fits take about two thirds of an evaluation), so the others fill in beside it.
POOL_ORDER = tuple(sorted(MODELS, key=lambda name: -_cost(name)))
#: The learner whose babbling stream runs in the main process, beside the pool: the
#: costliest. The babbling's facts of a run (blocked steps, bounces) are its stream's.
MAIN_LEARNER = max(LEARNERS, key=_cost)


def _fresh_models(config, body, name, keys, seed):
    """Return the models of a strategy that does not learn: one per evaluation, seeded."""
    s = strategy(name)
    return [s.build(body.space, s.config_of(config), s.trial_rng(seed, step, tool))
            for step, tool in keys]


def _seeded_snapshots(name, models, keys, seed):
    """
    Return a strategy's learned snapshots, each with its trial's generator if it draws.

    The controller gives its model that generator when a ``reach`` phase begins; copies
    here, so that a snapshot stays as it was taken.
    """
    s = strategy(name)
    if s.trial_generator is None:
        return models
    copies = [_copy(model) for model in models]
    for model, (step, tool) in zip(copies, keys):
        s.seed_trial(model, seed, step, tool)
    return copies


def _evaluate_model(config, body, task, name, models, keys, seed):
    """
    Evaluate one model's snapshots of one body, all in one batch.

    :param task: the body's task of ``config.eval.protocol``: for ``continuous``, the
        list of its target sequences.
    :param name: one of :data:`MODELS`.
    :param models: that model's snapshots (None for what learns nothing: a strategy's
        models are then built afresh for each evaluation, with its trial's generator).
    :param keys: ``(step, tool)`` of each snapshot.
    :return: ``(snapshots, stops or targets)`` errors (m); the stops of every sequence,
        one sequence after the other.
    """
    ev = config.eval
    n = len(keys)
    static = ev.protocol == 'static'

    def continuous(policy):
        return np.concatenate([run_continuous_batch(policy, body, one, ev.measure)
                               for one in task], axis=1)
    if name == 'oracle':  # it learns nothing: one run serves every snapshot
        oracle = Oracle(body, config.oracle.resolve(config.dsm))
        if static:
            errors = run_static_batch(OracleBatch(oracle, task.n_targets), body, task)
            return np.tile(errors, (n, 1))
        return np.repeat(continuous(OracleBatch(oracle, 1)), n, axis=0)
    # A static task's arms: one block of targets per snapshot.
    arms = np.repeat(np.arange(n), task.n_targets) if static else None
    if name == 'NN':
        policy = NNBatch(models, arms)
    else:
        if models is None:
            models = _fresh_models(config, body, name, keys, seed)
        else:
            models = _seeded_snapshots(name, models, keys, seed)
        policy = strategy(name).batch(models, arms)
    if static:
        return run_static_batch(policy, body, _tile(task, n)).reshape(n, task.n_targets)
    return continuous(policy)


def _group_jobs(config, body, tasks, snapshots, seed):
    """Return, per model in :data:`POOL_ORDER`, the arguments of :func:`_evaluate_model`."""
    key = '_tool' if snapshots[0]['tool'] else ''
    task = tasks[('sequences' if config.eval.protocol == 'continuous' else 'static') + key]
    keys = [(s['step'], s['tool']) for s in snapshots]
    return {name: (config, body, task, name,
                   [s[name] for s in snapshots] if name in snapshots[0] else None, keys, seed)
            for name in POOL_ORDER}


def _seed_sequences(seed):
    """Return a run's seeds: the shared random babbling's, the continuous and static tasks'."""
    return np.random.SeedSequence(seed).spawn(3)


def seed_tasks(config, seed):
    """
    Return a run's arm, the arm with the tool and the reaching tasks of seed ``seed``.

    The tasks draw from the seed's own generators (:func:`_seed_sequences`), so they are
    the same whatever else the run computes.
    """
    rng_task, rng_static = (np.random.default_rng(s) for s in _seed_sequences(seed)[1:])
    arm = config.arm.body(config.tool.length)
    tool_arm = arm.with_tool(config.tool.length)
    return arm, tool_arm, build_tasks(config, arm, tool_arm, rng_task, rng_static, seed)


def _streams(config):
    """
    Return the babbling streams of a run: ``{key: learners it feeds}``.

    Every learner that seeks its own goals (``babble.goal_models``) babbles on its own
    arm (key: its name); the random babbling drives one arm for all the others (key
    ``shared``), as those arms would stay identical. A reference that learns (NN)
    learns from the stream of the strategy it follows (DSM's).
    """
    seekers = config.babble.goal_models if config.babble.mode == 'goal' else ()
    streams = {name: (name,) for name in seekers}
    shared = tuple(n for n in LEARNERS if n not in seekers)
    if shared:
        streams['shared'] = shared
    for reference in REFERENCES:
        for key, names in streams.items():
            if reference.follows in names:
                streams[key] = names + (reference.name,)
    return streams


def _share_parts(learners):
    """
    Let a learner made of parts read those that another learner of the stream learns.

    COMBINED's AS and DSM, beside an AS and a DSM of their configurations, would learn
    exactly what those learn from the same samples: a third of a seed's babbling, done
    twice (``CombinedStrategy.share``).
    """
    for model in learners.values():
        for group, name in getattr(model, 'shareable', {}).items():
            other = learners.get(name)
            if other is not None and other.config == model.parts[group].config:
                model.share(group, other)


def _babble_stream(config, seed, key, names, tick=None, at_tool=None):
    """
    Babble one stream of a run (see :func:`_streams`) over the whole protocol.

    The streams share nothing (arm, generator, learners), so running them one after
    the other, or in different processes, gives what running them in step would.

    :param names: the learners it feeds.
    :param tick: progress callback (called per step and per snapshot), or None.
    :param at_tool: called with the snapshots before the tool once they are all taken.
    :return: dict: ``snapshots`` (``{tool: [{'step', 'tool', name: copy}]}``), the
        explorer's ``blocked_steps``, ``bounces``, ``goals`` (``[drawn, reached]`` or
        None) and ``neurons_per_layer`` (``{learner: counts}`` of the learners that have
        layers).
    """
    arm = config.arm.body(config.tool.length)
    tool_arm = arm.with_tool(config.tool.length)

    def make(name):
        if name == NearestInverse.name:
            return NearestInverse(arm.space)
        s = strategy(name)
        # A learner that draws (COMBINED's RL, in its own goal babbling) draws from the
        # seed's generator outside its trials, as the controller's model does.
        return s.build(arm.space, s.config_of(config),
                       np.random.default_rng(seed) if s.generator else None)

    learners = {name: make(name) for name in names}
    _share_parts(learners)
    if key == 'shared':
        rng_babble = np.random.default_rng(_seed_sequences(seed)[0])
        explorer = RandomBabbling(arm.space, rng_babble, config.babble)
    else:
        explorer = GoalBabbling(arm, strategy(key).exploration_rng(seed), config.babble,
                                learners[key].act)
    tick = tick if tick is not None else (lambda n=1: None)
    snapshots = {False: [], True: []}

    def snapshot(step, tool):
        snapshots[tool].append({'step': step, 'tool': tool,
                                **{name: _copy(model) for name, model in learners.items()}})
        tick()

    body, tool_on = arm, False
    theta = arm.mid_posture()
    for step in range(config.steps + 1):
        if config.has_tool and step == config.tool.at_step:
            snapshot(step, False)  # the last evaluation without the tool
            if at_tool is not None:
                at_tool(snapshots[False])
            body, tool_on = tool_arm, True
            if isinstance(explorer, GoalBabbling):
                explorer.body = tool_arm
            # The hand jumps when the tool is taken: the sample stream is broken.
            for model in learners.values():
                model.reset()
            snapshot(step, True)
        elif evaluates_at(config, step):
            snapshot(step, tool_on)
        if step == config.steps:
            break
        x = body.forward(theta)
        # The hand is at hand: a goal babbler would compute it again.
        command = explorer.command(theta, x)
        for model in learners.values():
            model.learn(theta, command, x)
        theta = body.step(theta, command)
        tick()
    return {'snapshots': snapshots, 'blocked_steps': explorer.blocked_steps,
            'bounces': explorer.bounces,
            'goals': ([explorer.goals, explorer.reached]
                      if isinstance(explorer, GoalBabbling) else None),
            'neurons_per_layer': {name: model.neurons_per_layer
                                  for name, model in learners.items()
                                  if hasattr(model, 'neurons_per_layer')}}


def _join(streams):
    """Join lists of snapshots of several streams, taken at the same steps, into one."""
    return [{key: value for snap in group for key, value in snap.items()}
            for group in zip(*streams)]


def run_seed(config, seed_index=0, progress=None, pool=None):
    """
    Run the protocol for one seed.

    :param config: a :class:`KatanaExperimentConfig`.
    :param seed_index: the run's seed is ``config.seed + seed_index``.
    :param progress: optional callback ``progress(units)`` (see :func:`work_units`).
    :param pool: optional :class:`concurrent.futures.Executor` of processes. With one,
        the babbling streams other than :data:`MAIN_LEARNER`'s (see :func:`_streams`) run
        in it beside that one's, and each model's evaluation of a group is a job in it:
        the group before the tool as soon as the tool is taken (while the babbling goes
        on here), the last group when the babbling ends. The results are those of a run without a
        pool, bit for bit (the same streams and batches are computed, elsewhere).
    :return: dict with ``seed``, ``evaluations`` (list of dicts: ``step``, ``tool``,
        ``neurons`` per model, ``errors`` per model as arrays in metres), the task
        facts and ``wall_time_s``.
    """
    started = time.perf_counter()
    tick = _Ticker(progress)
    seed = config.seed + seed_index
    arm, tool_arm, tasks = seed_tasks(config, seed)
    feeds = _streams(config)
    # The costliest learner's stream runs here (and reports progress); the others run in
    # the pool if there is one, else here after it.
    main = next(key for key, names in feeds.items() if MAIN_LEARNER in names)
    others = {key: pool.submit(_babble_stream, config, seed, key, names)
              for key, names in feeds.items() if key != main} if pool is not None else {}
    jobs, errors = {}, {}  # tool -> {model: future}, tool -> {model: errors}

    def evaluate(tool, group):
        """Evaluate a group here, or send its models to the pool."""
        args = _group_jobs(config, tool_arm if tool else arm, tasks, group, seed)
        if pool is not None:
            jobs[tool] = {name: pool.submit(_evaluate_model, *a) for name, a in args.items()}
            return
        errors[tool] = {}
        for name in MODELS:
            errors[tool][name] = _evaluate_model(*args[name])
            tick(_units(config))

    def at_tool(before):
        # With a pool, the group before the tool is evaluated while the babbling goes on.
        if pool is not None:
            evaluate(False, _join([before] + [f.result()['snapshots'][False]
                                              for f in others.values()]))

    parts = {main: _babble_stream(config, seed, main, feeds[main], tick, at_tool)}
    for key, names in feeds.items():
        if key != main:
            parts[key] = (others[key].result() if key in others
                          else _babble_stream(config, seed, key, names))
    babble_time = time.perf_counter() - started
    snapshots = {tool: _join([part['snapshots'][tool] for part in parts.values()])
                 for tool in (False, True)}
    for tool in (False, True):
        if snapshots[tool] and tool not in jobs:
            evaluate(tool, snapshots[tool])
    for tool, futures in sorted(jobs.items()):
        errors[tool] = {}
        for name in MODELS:
            errors[tool][name] = futures[name].result()
            tick(_units(config))
    evaluations = []
    for tool in errors:
        for j, snap in enumerate(snapshots[tool]):
            evaluations.append({
                'step': snap['step'], 'tool': tool,
                'neurons': {name: snap[name].n_neurons if name in snap else 0
                            for name in MODELS},
                'errors': {name: np.asarray(errors[tool][name][j]) for name in MODELS}})
    tick.flush()
    evaluations.sort(key=lambda e: (e['step'], e['tool']))
    # The babbling's facts are those of the main learner's stream.
    babbling = parts[main]
    return {'seed': seed, 'evaluations': evaluations, 'target_scale': tasks['scale'],
            'blocked_steps': babbling['blocked_steps'], 'bounces': babbling['bounces'],
            'goals': {key: parts[key]['goals'] for key in feeds
                      if parts[key]['goals'] is not None},
            'neurons_per_layer': {name: counts for part in parts.values()
                                  for name, counts in part['neurons_per_layer'].items()},
            'babble_time_s': babble_time, 'wall_time_s': time.perf_counter() - started}


# -- several seeds ------------------------------------------------------------------

_QUEUE = None


def _init_worker(progress_queue):
    global _QUEUE
    _QUEUE = progress_queue


def _worker(config, seed_index):
    def report(units):
        if _QUEUE is not None:
            _QUEUE.put(units)
    return run_seed(config, seed_index, report)


def run_seeds(config, seeds=1, progress=None):
    """
    Run ``seeds`` seeds, in parallel processes when ``config.workers > 1``.

    A single seed with ``config.workers > 1`` runs here, its evaluations in a pool of
    ``workers`` processes (see :func:`run_seed`); the results are the same either way.

    :param progress: optional callback ``progress(units)``.
    :return: list of :func:`run_seed` results, in seed order.
    """
    seeds = int(seeds)
    if seeds < 1:
        raise ValueError(f'seeds must be >= 1, got {seeds}')
    # fork where there is one: a script calling this needs no __main__ guard.
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context('fork' if 'fork' in methods else 'spawn')
    if seeds == 1 and config.workers > 1:
        # One seed: the other workers evaluate while this process babbles.
        with concurrent.futures.ProcessPoolExecutor(config.workers,
                                                    mp_context=context) as pool:
            return [run_seed(config, 0, progress, pool)]
    workers = min(config.workers, seeds)
    if workers == 1:
        return [run_seed(config, k, progress) for k in range(seeds)]
    progress_queue = context.Queue()
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context,
                                                initializer=_init_worker,
                                                initargs=(progress_queue,)) as pool:
        futures = [pool.submit(_worker, config, k) for k in range(seeds)]
        pending = set(futures)
        while pending:
            done, pending = concurrent.futures.wait(pending, timeout=0.2)
            while True:
                try:
                    units = progress_queue.get_nowait()
                except queue_module.Empty:
                    break
                if progress is not None:
                    progress(units)
        return [f.result() for f in futures]


def reproduce(out_dir, seeds=1, overrides=None, progress=True, profile=None):
    """
    Run the 4-DOF experiment and write figures, CSV curves and summaries to ``out_dir``.

    :param out_dir: output directory (created).
    :param seeds: number of seeds (run in parallel processes, ``workers`` at a time).
    :param overrides: dotted-name parameter overrides, e.g. ``{'dsm.vigilance': 0.01}``.
    :param progress: show a progress bar on stderr.
    :param profile: a profile name or params file (see :func:`make_config`).
    :return: the summary (also written as ``summary.json``), with ``files`` written.
    :raises ConfigError: for an unknown parameter or a bad value.
    """
    from katana_sm.experiments import katana_figures
    from tqdm import tqdm
    config = make_config(overrides, profile)
    os.makedirs(out_dir, exist_ok=True)
    started = time.perf_counter()
    total = work_units(config) * int(seeds)
    with tqdm(total=total, desc=f'katana x{seeds} seed(s)', disable=not progress,
              unit='step', unit_scale=True, leave=False) as bar:
        results = run_seeds(config, seeds, bar.update)
    wall = time.perf_counter() - started
    summary = katana_figures.summarise(results, config, wall)
    summary['profile'] = 'paper' if profile is None else str(profile)
    files = katana_figures.write_all(results, summary, config, out_dir)
    summary['files'] = files
    return summary


__all__ = ['ArmConfig', 'as_dict', 'build_tasks', 'EvalConfig', 'KatanaExperimentConfig',
           'make_config', 'MODELS', 'OracleGroupConfig', 'reproduce', 'run_seed', 'run_seeds',
           'ToolConfig']
