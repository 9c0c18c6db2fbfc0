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
Random motor babbling: each joint -1, 0 or +1, held for a random number of steps.

Every joint draws its command uniformly from {-1, 0, +1} and holds it for a
number of steps drawn uniformly from ``[hold_min, hold_max]``; then it draws
again. What happens at a joint limit is the ``limit`` parameter, because it
decides what the learners see there:

- ``push`` (default): a joint that reaches a limit keeps pushing into it for
  ``dwell`` more steps, then bounces (its command flips sign for the rest of
  its hold). While it pushes, the arm clamps it and the hand does not move
  along it, so the learners see the command and no effect: a blocked joint
  does not move.
- ``turn``: a joint whose next step would cross a limit flips sign before the
  step, so it never touches the limit and the learners never see a blocked
  joint (what the first trial did).

:class:`GoalBabbling` (``mode='goal'``, an extension) chooses its own goals
instead: every ``goal_every`` steps the hand position of a uniform random
posture, reached with a model's own action selection (the learner itself),
each joint's command replaced by the random babbling's with probability
``goal_noise``. With ``goal_home`` the arm goes back to its rest posture (the
mid-range one) after each goal, moving its joints straight there, as in Rolf
and Steil's goal babbling, so every goal is sought from the same place;
``goal_tolerance_m`` ends a goal as soon as the hand is that near. The step
budget is the same; only where the steps go changes.

Goals sought from home never reach where a long random walk folds the arm, which is
where the continuous task goes. ``sweep_share`` (an extension, 0 = off) gives that
share of the goal babbler's steps to **joint-space sweeps** instead: a private random
walk of the joints (the random babbling's own law, ``sweep_walk`` steps at a time,
never executed) picks a posture, and the arm moves its joints straight there, every
joint at once, each joint's command replaced by the random babbling's with
probability ``sweep_noise`` (so that the joints' effects do not always come in the
same ratio). The walk goes on from where it stopped,
so its postures spread as the task's random walk does; the sweep starts from wherever
the arm is and is not followed by the way home, so the next goal is sought from a
folded posture. A sweep starts in place of a goal whenever the steps swept so far are
short of the share of all steps, so the share holds to within one sweep.

All randomness comes from one seeded ``numpy.random.Generator``.
"""

import dataclasses
import typing

from katana_sm.core.body import step_toward
from katana_sm.core.config import check, check_choice, check_range
import numpy as np


@dataclasses.dataclass(frozen=True)
class BabblingConfig:
    """
    Parameters of the random babbling.

    :param hold_min: shortest hold of a command (steps).
    :param hold_max: longest hold of a command (steps).
    :param limit: ``push`` (push ``dwell`` blocked steps into a limit, then bounce) or
        ``turn`` (bounce before touching the limit).
    :param dwell: blocked steps pushed into a limit before bouncing (``push`` only).
    :param mode: ``random`` (the paper's) or ``goal`` (:class:`GoalBabbling`).
    :param goal_every: steps spent on each goal (``goal`` only).
    :param goal_noise: probability that a joint's command is the random babbling's
        instead of the model's (``goal`` only).
    :param goal_home: go back to the rest posture after each goal (``goal`` only).
    :param goal_tolerance_m: a goal ends early once the hand is within this distance
        of it (world units; 0 = never, ``goal`` only).
    :param goal_models: the learners that seek goals with their own actions (``goal``
        only); the others learn from the random babbling.
    :param sweep_share: share of the goal babbler's steps spent on joint-space sweeps
        (``goal`` only; 0 = none, the default).
    :param sweep_walk: steps of the private random walk between two sweeps' postures.
    :param sweep_noise: probability that a joint's command in a sweep is the random
        babbling's instead of the straight move.
    :param sweep_steps_max: longest sweep (steps); it ends there even if the posture is
        not reached.
    """

    hold_min: int = 1
    hold_max: int = 100
    limit: str = 'push'
    dwell: int = 1
    mode: str = 'random'
    goal_every: int = 300
    goal_noise: float = 0.2
    goal_home: bool = False
    goal_tolerance_m: float = 0.0
    goal_models: typing.Tuple[str, ...] = dataclasses.field(
        default_factory=lambda: tuple(s.name for s in _exploring()))
    sweep_share: float = 0.0
    sweep_walk: int = 300
    sweep_noise: float = 0.3
    sweep_steps_max: int = 400

    def __post_init__(self):
        check_range('hold_min', self.hold_min, 1, 1_000_000)
        check_range('hold_max', self.hold_max, 1, 1_000_000)
        check('hold_max', self.hold_max >= self.hold_min,
              f'must be >= hold_min ({self.hold_min}), got {self.hold_max}')
        check_choice('limit', self.limit, ('push', 'turn'))
        check_range('dwell', self.dwell, 0, 1_000_000)
        check_choice('mode', self.mode, ('random', 'goal'))
        check_range('goal_every', self.goal_every, 1, 1_000_000)
        check_range('goal_noise', self.goal_noise, 0.0, 1.0)
        check_choice('goal_home', self.goal_home, (True, False))
        check_range('goal_tolerance_m', self.goal_tolerance_m, 0.0, 10.0)
        for name in self.goal_models:
            check_choice('goal_models', name, tuple(s.name for s in _exploring()))
        check_range('sweep_share', self.sweep_share, 0.0, 1.0)
        check_range('sweep_walk', self.sweep_walk, 1, 1_000_000)
        check_range('sweep_noise', self.sweep_noise, 0.0, 1.0)
        check_range('sweep_steps_max', self.sweep_steps_max, 1, 1_000_000)
        for name in ('hold_min', 'hold_max', 'dwell', 'goal_every', 'sweep_walk',
                     'sweep_steps_max'):
            check(name, isinstance(getattr(self, name), int), 'must be an integer')


def _exploring():
    """Return the strategies that can seek their own goals (lazily: they import models)."""
    from katana_sm.core.strategies import exploring
    return exploring()


def exploration_generator(seed, model_name):
    """
    Return the generator of ``model_name``'s own exploration for run seed ``seed``.

    Each strategy that can explore names its stream of ``numpy.random.SeedSequence``
    (:attr:`~katana_sm.core.strategies.strategy.Strategy.exploration_stream`), one no
    other piece draws from; the harness and the nodes agree.
    """
    from katana_sm.core.strategies import strategy
    return strategy(model_name).exploration_rng(seed)


class RandomBabbling:
    """
    Random babbling of the joints of a body, one command per call.

    :param space: the body's :class:`~katana_sm.core.space.SensorimotorSpace` (its
        joint limits and step).
    :param rng: a ``numpy.random.Generator``.
    :param config: a :class:`BabblingConfig`.
    """

    def __init__(self, space, rng, config=None):
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self.config = config if config is not None else BabblingConfig()
        if not isinstance(self.config, BabblingConfig):
            raise TypeError('config must be a BabblingConfig')
        self.rng = rng
        self.low = np.array(space.joint_low)
        self.high = np.array(space.joint_high)
        self.step_size = float(space.step)
        n = space.n_joints
        self._command = np.zeros(n)
        self._remaining = np.zeros(n, dtype=int)
        self._pushed = np.zeros(n, dtype=int)
        #: Steps commanded into a limit so far (the learners saw them blocked).
        self.blocked_steps = 0
        #: Bounces at limits so far.
        self.bounces = 0

    def state(self):
        """Return a copy of the transient state, to rewind with :meth:`restore`."""
        return (self._command.copy(), self._remaining.copy(), self._pushed.copy(),
                self.blocked_steps, self.bounces)

    def restore(self, state):
        """Rewind to a :meth:`state` (the generator is not rewound: new draws follow)."""
        command, remaining, pushed, self.blocked_steps, self.bounces = state
        self._command, self._remaining, self._pushed = (command.copy(), remaining.copy(),
                                                        pushed.copy())

    def redraw(self):
        """End every joint's hold now: the next command is drawn afresh."""
        self._remaining[:] = 0

    def command(self, theta, x_hand=None):
        """
        Return the next command for posture ``theta``.

        :param theta: joint positions (rad), shape ``(n,)``.
        :param x_hand: unused (random babbling does not look at the hand); there so that
            every explorer is called alike.
        :return: command in {-1, 0, +1} per joint, shape ``(n,)``.
        """
        theta = np.asarray(theta, dtype=float)
        cfg = self.config
        redraw = self._remaining <= 0
        if np.any(redraw):
            k = int(redraw.sum())
            self._command[redraw] = self.rng.integers(-1, 2, size=k).astype(float)
            self._remaining[redraw] = self.rng.integers(cfg.hold_min, cfg.hold_max + 1, size=k)
        command = self._command
        tol = 1e-9 * self.step_size
        if cfg.limit == 'turn':
            beyond = (((command > 0) & (theta + self.step_size > self.high + tol))
                      | ((command < 0) & (theta - self.step_size < self.low - tol)))
            command[beyond] = -command[beyond]
            self.bounces += int(beyond.sum())
        else:
            at_limit = (((command > 0) & (theta >= self.high - tol))
                        | ((command < 0) & (theta <= self.low + tol)))
            bounce = at_limit & (self._pushed >= cfg.dwell)
            push = at_limit & ~bounce
            # The count survives a new draw, so a joint never pushes more than dwell
            # steps in a row; it restarts once the joint has left the limit.
            self._pushed[push] += 1
            self._pushed[~at_limit] = 0
            command[bounce] = -command[bounce]
            self.blocked_steps += int(push.sum())
            self.bounces += int(bounce.sum())
        self._remaining -= 1
        return command.copy()


class GoalBabbling:
    """
    Goal babbling: reach self-chosen goals with a model's own actions, noise mixed in.

    :param body: the body (``forward``, joint limits); assign :attr:`body` when it
        changes (a tool), so goals stay reachable.
    :param rng: a ``numpy.random.Generator`` (goals, noise and the random babbling).
    :param config: a :class:`BabblingConfig` (``goal_every``, ``goal_noise`` and the
        random babbling's own parameters).
    :param policy: ``policy(theta, x_hand, x_target) -> command``, e.g. a model's ``act``.
    :param home: the rest posture of ``goal_home`` (default the body's mid-range one).
    """

    def __init__(self, body, rng, config, policy, home=None):
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        self.config = config if config is not None else BabblingConfig(mode='goal')
        self.body = body
        self.rng = rng
        self.policy = policy
        self.random = RandomBabbling(body.space, rng, self.config)
        self.goal = None
        self._on_goal = 0
        self.home = np.asarray(body.mid_posture() if home is None else home, dtype=float)
        self._homing = False
        #: Goals drawn so far.
        self.goals = 0
        #: Goals the hand came within ``goal_tolerance_m`` of.
        self.reached = 0
        # The sweeps' private random walk: its posture and its own babbler, built on
        # first use so that with ``sweep_share`` 0 nothing more is drawn.
        self._walker = None
        self._walk_theta = self.home.copy()
        self._sweep_to = None
        self._on_sweep = 0
        #: Steps commanded so far, and those of them spent sweeping.
        self.steps = 0
        self.swept_steps = 0
        #: Sweeps started so far.
        self.sweeps = 0

    @property
    def blocked_steps(self):
        return self.random.blocked_steps

    @property
    def bounces(self):
        return self.random.bounces

    def command(self, theta, x_hand=None):
        """
        Return the next command for posture ``theta`` (shape ``(n,)``).

        :param x_hand: the hand as seen (default: where the body's kinematics put it);
            the goals are drawn with the kinematics either way.
        """
        self.steps += 1
        space = self.body.space
        cfg = self.config
        theta = np.asarray(theta, dtype=float)
        if self._sweep_to is not None:
            wanted = step_toward(self._sweep_to, theta, space.step)
            if np.any(np.abs(wanted) >= 0.5) and self._on_sweep < cfg.sweep_steps_max:
                return self._swept(theta, wanted)
            self._sweep_to = None
        x_hand = self.body.forward(theta) if x_hand is None else np.asarray(x_hand, float)
        if self.goal is not None and cfg.goal_tolerance_m > 0.0 and not self._homing and \
                np.linalg.norm(x_hand - self.goal) <= cfg.goal_tolerance_m:
            self.reached += 1
            self._end_goal()
        elif self.goal is not None and self._on_goal >= cfg.goal_every and not self._homing:
            self._end_goal()
        if self._homing:
            # Straight back to the rest posture, joint by joint, the last step a fraction.
            to_home = step_toward(self.home, theta, space.step)
            if np.any(np.abs(to_home) >= 0.5):
                return to_home
            self._homing = False
            self.goal = None
        if self.goal is None and cfg.sweep_share > 0.0 and \
                self.swept_steps < cfg.sweep_share * (self.steps - 1):
            self._sweep_to = self._walk()
            self._on_sweep = 0
            self.sweeps += 1
            return self._swept(theta, step_toward(self._sweep_to, theta, space.step))
        if self.goal is None:
            posture = self.rng.uniform(space.joint_low, space.joint_high)
            self.goal = self.body.forward(posture)
            self._on_goal = 0
            self.goals += 1
        self._on_goal += 1
        wanted = np.asarray(self.policy(theta, x_hand, self.goal), dtype=float)
        return self._mixed(theta, wanted, self.config.goal_noise)

    def _walk(self):
        """Advance the sweeps' random walk by ``sweep_walk`` steps; return its posture."""
        if self._walker is None:
            self._walker = RandomBabbling(self.body.space, self.rng, self.config)
        theta = self._walk_theta
        for _ in range(self.config.sweep_walk):
            theta = self.body.step(theta, self._walker.command(theta))
        self._walk_theta = theta
        return theta.copy()

    def _swept(self, theta, wanted):
        """Return one step of a sweep, the random babbling's commands mixed in."""
        self._on_sweep += 1
        self.swept_steps += 1
        return self._mixed(theta, wanted, self.config.sweep_noise)

    def _mixed(self, theta, wanted, share):
        """Replace each joint's ``wanted`` command by the random babbling's with ``share``."""
        noise = self.random.command(theta)
        replace = self.rng.random(self.body.space.n_joints) < share
        return np.where(replace, noise, wanted)

    def _end_goal(self):
        if self.config.goal_home:
            self._homing = True
        else:
            self.goal = None
