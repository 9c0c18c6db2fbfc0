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
The strategies together, as the paper's discussion proposes: DSM, AS and RL on one arm.

"Both AS and RS models can learn in parallel": an :class:`AbsoluteStrategy` and a
:class:`DynamicSensoryMotor` learn side by side from every sample of one stream; a
:class:`ReinforcementStrategy`, which learns nothing from babbling, is the back-up.
At every step a stated rule (:class:`SwitchRule`) chooses which of the three acts,
from the hand-target distances the arm has seen in the trial:

1. **DSM** acts while it makes progress: a target is *stalled on* when the distance has
   fallen by less than ``progress_m`` over the last ``window`` steps of DSM and is
   still above ``far_m``.
2. At a stall, **AS** takes over (the relative strategy cannot make a detour, the
   absolute one can): its joints go straight toward the posture it associates with
   the target, which is one the arm has been in while learning. It hands back to DSM
   when its command is zero (it is there), when the hand comes within ``far_m``, or
   after ``as_steps`` steps.
3. At a second stall before the hand has come within ``far_m`` again, **RL** acts
   for ``rl_steps`` steps (or until the hand is within ``far_m``), starting afresh,
   then DSM again. Further stalls alternate AS and RL; coming within ``far_m`` of the
   target starts the sequence again from AS.

The rule looks at distances only, never at a model's prediction, so the batched
policy (:class:`CombinedBatch`) makes the same choices as the model from the same
arrays. Within a trial the rule's state (its mode, the window, the fallbacks since the
last success) is transient: :meth:`CombinedStrategy.start_trial` and ``reset`` clear
it, as they clear RL's weights.
"""

import copy
import dataclasses

from katana_sm.core.absolute import AbsoluteStrategy, ASConfig
from katana_sm.core.config import check, check_range
from katana_sm.core.dsm import DSMConfig, DynamicSensoryMotor
from katana_sm.core.model import Model
from katana_sm.core.reinforcement import ReinforcementStrategy, RLConfig
import numpy as np

#: The parts, in the order of the rule's modes (mode ``k`` is ``PARTS[k]``).
PARTS = ('dsm', 'as', 'rl')
DSM, AS, RL = range(3)


@dataclasses.dataclass(frozen=True)
class CombinedConfig:
    """
    The combined strategy's configuration (the ``combined.*`` parameters).

    The rule's, then its parts', one nested group each: ``combined.as.*``,
    ``combined.dsm.*``, ``combined.rl.*`` are the keys of the standalone ``as.*``,
    ``dsm.*``, ``rl.*`` (with the same values, its AS and DSM learn what those learn).

    :param window: steps of DSM over which its progress is judged.
    :param progress_m: DSM stalls when the distance fell by less than this over the
        window (m) ...
    :param far_m: ... and is still above this (m); within it the target counts as
        reached, and the fallbacks start again from AS.
    :param as_steps: longest hand-over to AS (steps).
    :param rl_steps: length of a hand-over to RL (steps).
    :param as_: its AS's (:class:`~katana_sm.core.absolute.ASConfig`).
    :param dsm: its DSM's (:class:`~katana_sm.core.dsm.DSMConfig`).
    :param rl: its RL's (:class:`~katana_sm.core.reinforcement.RLConfig`).
    """

    window: int = 10
    progress_m: float = 0.002
    far_m: float = 0.02
    as_steps: int = 200
    rl_steps: int = 40
    as_: ASConfig = dataclasses.field(default_factory=ASConfig)
    dsm: DSMConfig = dataclasses.field(default_factory=DSMConfig)
    rl: RLConfig = dataclasses.field(default_factory=RLConfig)

    def __post_init__(self):
        for name in ('window', 'as_steps', 'rl_steps'):
            check(name, isinstance(getattr(self, name), int) and
                  not isinstance(getattr(self, name), bool), 'must be an integer')
        check_range('window', self.window, 1, 100_000)
        check_range('progress_m', self.progress_m, 0.0, 10.0)
        check_range('far_m', self.far_m, 0.0, 10.0)
        check_range('as_steps', self.as_steps, 1, 1_000_000)
        check_range('rl_steps', self.rl_steps, 1, 1_000_000)
        for name, kind in (('as_', ASConfig), ('dsm', DSMConfig), ('rl', RLConfig)):
            check(name.rstrip('_'), isinstance(getattr(self, name), kind),
                  f'must be a {kind.__name__}')


def distances(x_hand, x_target):
    """
    Return the hand-target distances of rows ``(b, m)`` (m), ``(b,)``.

    The one formula of the rule, for one arm as for a batch, so that both compare the
    same bits with its thresholds.
    """
    d = np.asarray(x_target, dtype=float) - np.asarray(x_hand, dtype=float)
    return np.sqrt(np.sum(d * d, axis=-1))


class SwitchRule:
    """
    The choice of the acting part for ``n_arms`` arms, each in its own trial.

    Call :meth:`choose` with each arm's hand-target distance before it acts, then
    :meth:`acted` with the command it was given. Arrays are per arm; only the arms
    named in a call change.

    :param config: a :class:`CombinedConfig` (its rule's fields are read).
    :param n_arms: number of arms.
    """

    def __init__(self, config, n_arms):
        self.config = config
        self.n_arms = int(n_arms)
        self.reset()

    def reset(self, arms=None):
        """Start the trials of ``arms`` (default all): DSM acts, nothing seen."""
        if arms is None:
            n, w = self.n_arms, self.config.window + 1
            #: The part acting (``DSM``, ``AS`` or ``RL``), per arm.
            self.mode = np.zeros(n, dtype=int)
            #: Steps in the current mode.
            self.steps = np.zeros(n, dtype=int)
            #: Stalls since the hand was last within ``far_m``.
            self.fallbacks = np.zeros(n, dtype=int)
            #: Whether AS's last command was zero (it stands at its goal).
            self.arrived = np.zeros(n, dtype=bool)
            #: The last ``window + 1`` distances under DSM, oldest first (0 before),
            #: and their count.
            self.history = np.zeros((n, w))
            self.seen = np.zeros(n, dtype=int)
            #: Steps each part acted, per arm.
            self.chosen = np.zeros((n, len(PARTS)), dtype=int)
            return
        self.mode[arms] = DSM
        self.steps[arms] = 0
        self.fallbacks[arms] = 0
        self.arrived[arms] = False
        self.history[arms] = 0.0
        self.seen[arms] = 0
        self.chosen[arms] = 0

    def choose(self, arms, distance):
        """
        Return the part that acts now for each arm of ``arms``.

        :param arms: arm indices, ``(b,)``.
        :param distance: their hand-target distances now (m), ``(b,)``.
        :return: ``(mode, started_rl)``: the part per arm, and which of them begin a
            hand-over to RL (whose within-trial learning must start afresh).
        """
        cfg = self.config
        arms = np.asarray(arms, dtype=int)
        distance = np.asarray(distance, dtype=float)
        near = distance <= cfg.far_m
        self.fallbacks[arms[near]] = 0
        mode = self.mode[arms]
        steps = self.steps[arms]
        back = (((mode == AS) & (self.arrived[arms] | near | (steps >= cfg.as_steps)))
                | ((mode == RL) & (near | (steps >= cfg.rl_steps))))
        mode = np.where(back, DSM, mode)
        steps = np.where(back, 0, steps)
        self._forget(arms[back])
        under_dsm = mode == DSM
        # The window under DSM: the last window + 1 distances, the oldest first.
        rows = arms[under_dsm]
        self.history[rows, :-1] = self.history[rows, 1:]
        self.history[rows, -1] = distance[under_dsm]
        self.seen[rows] += 1
        gained = self.history[arms, 0] - distance
        stalled = (under_dsm & (self.seen[arms] > cfg.window) & ~near
                   & ~(gained >= cfg.progress_m))
        fallbacks = self.fallbacks[arms] + stalled
        self.fallbacks[arms] = fallbacks
        mode = np.where(stalled, np.where(fallbacks % 2 == 1, AS, RL), mode)
        steps = np.where(stalled, 0, steps)
        self._forget(arms[stalled])
        self.mode[arms] = mode
        self.steps[arms] = steps + 1
        self.chosen[arms, mode] += 1
        return mode, stalled & (mode == RL)

    def acted(self, arms, command):
        """Note each arm's command ``(b, n)``: an AS command of zero means it is there."""
        arms = np.asarray(arms, dtype=int)
        self.arrived[arms] = (self.mode[arms] == AS) & np.all(
            np.asarray(command, dtype=float) == 0.0, axis=1)

    def _forget(self, arms):
        self.history[arms] = 0.0
        self.seen[arms] = 0
        self.arrived[arms] = False

    _FIELDS = ('mode', 'steps', 'fallbacks', 'arrived', 'history', 'seen', 'chosen')

    def state(self):
        """Return the rule's arrays, by name (copies)."""
        return {name: getattr(self, name).copy() for name in self._FIELDS}

    def load(self, state):
        """
        Restore :meth:`state`'s arrays.

        :raises ValueError: for an array of the wrong shape, naming it.
        """
        for name in self._FIELDS:
            value = np.asarray(state[name], dtype=getattr(self, name).dtype)
            if value.shape != getattr(self, name).shape:
                raise ValueError(f'rule/{name} has shape {value.shape}, expected '
                                 f'{getattr(self, name).shape}')
            setattr(self, name, value.copy())


class CombinedStrategy(Model):
    """
    AS and DSM learning side by side from one stream, RL as the back-up, and a rule.

    :param space: the sensorimotor space.
    :param config: a :class:`CombinedConfig`.
    :param rng: the ``numpy.random.Generator`` of its RL part (the only randomness).
    """

    name = 'COMBINED'
    config_class = CombinedConfig
    #: Its parts that can be another learner's (:meth:`share`): group -> that model's name.
    shareable = {'as': AbsoluteStrategy.name, 'dsm': DynamicSensoryMotor.name}

    def __init__(self, space, config=None, rng=None):
        super().__init__(space, config)
        cfg = self.config
        #: The parts, by group: ``as``, ``dsm``, ``rl``.
        self.parts = {'dsm': DynamicSensoryMotor(space, cfg.dsm),
                      'as': AbsoluteStrategy(space, cfg.as_),
                      'rl': ReinforcementStrategy(space, cfg.rl, rng)}
        self.rule = SwitchRule(cfg, 1)
        self._paused = None
        self._shared = set()  # the parts another owner feeds (see :meth:`share`)

    @property
    def rng(self):
        """The generator its RL part draws from."""
        return self.parts['rl'].rng

    @rng.setter
    def rng(self, rng):
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self.parts['rl'].rng = rng

    @property
    def n_neurons(self):
        return self.parts['as'].n_neurons + self.parts['dsm'].n_neurons

    @property
    def neurons_per_layer(self):
        """Return its DSM's neurons per layer, then its AS's."""
        return self.parts['dsm'].neurons_per_layer + [self.parts['as'].n_neurons]

    @property
    def choices(self):
        """Steps each part acted in the current trial, ``{'dsm': k, 'as': k, 'rl': k}``."""
        return dict(zip(PARTS, (int(k) for k in self.rule.chosen[0])))

    def share(self, group, model):
        """
        Take ``model``, fed the same stream by its owner, as its part ``group``.

        With the same configuration and the same samples, its AS and DSM learn exactly
        what a standalone AS and DSM learn: where one stream feeds all three (the
        harness's random babbling), it reads theirs instead of learning it again.
        :meth:`learn` and :meth:`reset` then leave that part to its owner; a copy (through
        :meth:`state_dict`) owns all its parts again.

        :param group: ``'as'`` or ``'dsm'``.
        :param model: a fresh model of that part's class and configuration.
        :raises ValueError: for another group, class or configuration, or a model that
            has learned already.
        """
        if group not in self.shareable:
            raise ValueError(f'only the learning parts (as, dsm) can be shared, not {group!r}')
        part = self.parts[group]
        if type(model) is not type(part) or model.config != part.config:
            raise ValueError(f'the shared {group} part must be a {type(part).__name__} with '
                             f'its configuration')
        if model.n_neurons or part.n_neurons or not _same_space(model.space, self.space):
            raise ValueError(f'the shared {group} part must be fresh and of its space')
        self.parts[group] = model
        self._shared.add(group)

    def learn(self, theta, theta_dot, x_hand):
        """Give the sample to AS and to DSM (RL learns nothing from babbling)."""
        for group in ('as', 'dsm'):
            if group not in self._shared:
                self.parts[group].learn(theta, theta_dot, x_hand)

    def reset(self):
        for group, part in self.parts.items():
            if group not in self._shared:
                part.reset()
        self.rule.reset()

    def start_trial(self):
        """
        Begin a trial: the rule starts with DSM and RL forgets its weights.

        When it seeks its own goals, its babbling acts through the rule and RL too: their
        state (RL's generator included) is set aside for :meth:`end_trial`, so that the
        babbling resumes as in the harness, which reaches with snapshots.
        """
        rl = self.parts['rl']
        self._paused = (self.rule.state(), rl)
        self.parts['rl'] = ReinforcementStrategy(self.space, rl.config, copy.deepcopy(rl.rng))
        for part in self.parts.values():
            part.start_trial()
        self.rule.reset()

    def end_trial(self):
        """End the trial: the rule and RL are back as :meth:`start_trial` found them."""
        if self._paused is None:
            return
        state, rl = self._paused
        self._paused = None
        self.rule.load(state)
        self.parts['rl'] = rl

    def act(self, theta, x_hand, x_target):
        distance = distances(np.asarray(x_hand, float)[None], np.asarray(x_target, float)[None])
        (mode,), (restart,) = self.rule.choose([0], distance)
        part = self.parts[PARTS[mode]]
        if restart:
            part.reset()
        command = np.asarray(part.act(theta, x_hand, x_target), dtype=float)
        self.rule.acted([0], command[None])
        return command

    # -- checkpoints ------------------------------------------------------------------

    def _state(self):
        state = {}
        for group, part in self.parts.items():
            state.update({f'{group}/{key}': value for key, value in part.state_dict().items()})
        state.update({f'rule/{key}': value for key, value in self.rule.state().items()})
        return state

    def _load_state(self, state):
        rng = self.rng
        for group, part in self.parts.items():
            prefix = f'{group}/'
            inner = {key[len(prefix):]: value for key, value in state.items()
                     if key.startswith(prefix)}
            if 'model' not in inner:
                raise ValueError(f'the state has no {group} part')
            kwargs = {'rng': rng} if group == 'rl' else {}
            loaded = type(part).from_state_dict(inner, **kwargs)
            if loaded.config != part.config or not _same_space(loaded.space, self.space):
                raise ValueError(f'the {group} part was saved with another configuration '
                                 'or space than the combined model it is in')
            self.parts[group] = loaded
        self._shared = set()
        self.rule.load({key[len('rule/'):]: value for key, value in state.items()
                        if key.startswith('rule/')})


class CombinedBatch:
    """
    Batched combined strategy: each arm acts as its snapshot of a :class:`CombinedStrategy`.

    A :class:`SwitchRule` over all arms, and the batched policies of the parts: each
    step the arms are split by the part the rule chose, and each part acts for its
    own. Only the rule chooses, from distances only, so every arm takes the single
    model's choices.

    :param models: combined snapshots (not changed, except that the RL part draws
        from each snapshot's generator: give each its trial's).
    :param arms: snapshot index of each arm (default one arm per snapshot).
    """

    stateless = False

    def __init__(self, models, arms=None):
        from katana_sm.core.reaching import ASBatch, DSMBatch, RLBatch
        models = list(models)
        first = models[0]
        if any(m.config != first.config for m in models):
            raise ValueError('all COMBINED snapshots must share one config')
        self.space, self.config = first.space, first.config
        self.parts = (DSMBatch([m.parts['dsm'] for m in models], arms),
                      ASBatch([m.parts['as'] for m in models], arms),
                      RLBatch(first.space, first.config.rl, [m.rng for m in models], arms))
        self.n_arms = self.parts[0].n_arms
        self.rule = SwitchRule(self.config, self.n_arms)

    def reset(self):
        """Start every arm's trial: the parts' and the rule's transient state."""
        for part in self.parts:
            part.reset()
        self.rule.reset()

    def precompute(self, points):
        for part in self.parts:
            part.precompute(points)

    def act(self, arms, theta, x_hand, x_target, target_id):
        arms = np.asarray(arms, dtype=int)
        theta, x_hand = np.asarray(theta, float), np.asarray(x_hand, float)
        x_target, target_id = np.asarray(x_target, float), np.asarray(target_id)
        mode, restart = self.rule.choose(arms, distances(x_hand, x_target))
        if np.any(restart):
            self.parts[RL].forget(arms[restart])
        command = np.zeros((len(arms), self.space.n_joints))
        for k, part in enumerate(self.parts):
            rows = np.flatnonzero(mode == k)
            if len(rows):
                command[rows] = part.act(arms[rows], theta[rows], x_hand[rows],
                                         x_target[rows], target_id[rows])
        self.rule.acted(arms, command)
        return command


def _same_space(a, b):
    """Say whether two sensorimotor spaces are the same arrays."""
    ta, tb = a.to_arrays(), b.to_arrays()
    return ta.keys() == tb.keys() and all(np.array_equal(ta[k], tb[k]) for k in ta)
