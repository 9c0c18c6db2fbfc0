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
Reaching tasks and their runners (learning off).

Two tasks, both in world units:

- :class:`ContinuousTask`, the paper's: a fixed sequence of target positions
  (default 5000 iterations) recorded from the hand of the same arm during a
  separate random exploration with its own seed, in which the target stops
  ``n_stops`` times (default 120 cycles of moving then holding, evenly
  spread). The error is the hand-target distance at the end of each stop
  (``measure='stop_end'``) or when the target has just stopped
  (``'stop_start'``). One lost reach can spoil the stops after it.
- :class:`StaticTask`: targets from uniform random postures (their own seed),
  each reached from the same posture in at most ``max_steps`` steps; the error
  is the final distance.

Runners drive a model (``act``, ``reset``) or a *batch policy* (many arms in
lock-step, see :func:`batch_policy`): evaluations do not change a model, so
the evaluations of many snapshots of a model (or many targets) run as one
vectorised loop. A batch policy gives exactly the commands of its models
(the tests check it), except for ties between equidistant prototypes, which
a k-d tree may break differently from a scan.
"""

from katana_sm.core.absolute import AbsoluteStrategy
from katana_sm.core.babbling import RandomBabbling
from katana_sm.core.body import step_toward
from katana_sm.core.dsm import (DynamicSensoryMotor, local_linear_laws, nearest_l1,
                                recovery_state, support_tree)
from katana_sm.core.nearest_inverse import NearestInverse
from katana_sm.core.oracle import Oracle
from katana_sm.core.reinforcement import ReinforcementStrategy
from katana_sm.core.saw import l1_distances
from katana_sm.core.selection import (all_commands, both, choose_commands, limit_checker,
                                      posture_penalty, RECOVERY_WEIGHT, support_checker)
import numpy as np

#: Measure points of the continuous task.
MEASURES = ('stop_end', 'stop_start')


# -- tasks --------------------------------------------------------------------------


class ContinuousTask:
    """
    A fixed target sequence with stops.

    :param targets: target position per iteration (world units), ``(t, m)``.
    :param stop_start: first iteration of each stop (target still), ``(s,)``.
    :param stop_end: last iteration of each stop, ``(s,)``.
    :param start_posture: the posture every arm starts from, ``(n,)``.
    :param stop_postures: postures that put the hand on each stop's target (a proof
        that it is reachable), ``(s, n)``, or None.
    """

    def __init__(self, targets, stop_start, stop_end, start_posture, stop_postures=None):
        self.targets = np.asarray(targets, dtype=float)
        self.stop_start = np.asarray(stop_start, dtype=int)
        self.stop_end = np.asarray(stop_end, dtype=int)
        self.start_posture = np.asarray(start_posture, dtype=float)
        self.stop_postures = None if stop_postures is None else np.asarray(stop_postures, float)
        #: Exploration steps refused while recording (see :func:`make_continuous_task`).
        self.refused_steps = 0
        if self.targets.ndim != 2:
            raise ValueError(f'targets must have shape (t, m), got {self.targets.shape}')
        if self.stop_start.shape != self.stop_end.shape or np.any(self.stop_end <
                                                                  self.stop_start):
            raise ValueError('every stop must end at or after its start')

    @property
    def n_iterations(self):
        return len(self.targets)

    @property
    def n_stops(self):
        return len(self.stop_end)

    @property
    def stop_targets(self):
        """Target position during each stop, ``(s, m)``."""
        return self.targets[self.stop_end]

    def measure_indices(self, measure='stop_end'):
        """Return the iterations at which the error is measured."""
        if measure not in MEASURES:
            raise ValueError(f'measure must be one of {MEASURES}, got {measure!r}')
        return self.stop_end if measure == 'stop_end' else self.stop_start

    def scaled(self, factor, center, stop_postures=None):
        """Return the task with its targets scaled by ``factor`` about ``center``."""
        center = np.asarray(center, dtype=float)
        return ContinuousTask(center + factor * (self.targets - center), self.stop_start,
                              self.stop_end, self.start_posture, stop_postures)


def scale_points(points, factor, center):
    """Scale ``points`` by ``factor`` about ``center`` (world units)."""
    center = np.asarray(center, dtype=float)
    return center + factor * (np.asarray(points, dtype=float) - center)


def make_continuous_task(body, rng, n_iterations=5000, n_stops=120, hold_fraction=0.5,
                         babbling=None, start_posture=None, accept=None, accept_posture=None):
    """
    Record a continuous reaching task from a random exploration of ``body``.

    The iterations are cut into ``n_stops`` cycles of (nearly) equal length; in
    each, the target follows the exploring hand for the first ``1 - hold_fraction``
    of the cycle and then holds still where the hand stopped. The exploration
    starts from ``start_posture``, so the first target starts at the hand.

    :param body: the exploring body (its ``forward`` and ``step``).
    :param rng: the exploration's own ``numpy.random.Generator``.
    :param n_iterations: length of the sequence.
    :param n_stops: number of stops (cycles).
    :param hold_fraction: share of each cycle in which the target holds still.
    :param babbling: the exploration's :class:`~katana_sm.core.babbling.BabblingConfig`.
    :param start_posture: default the body's mid-range posture.
    :param accept: optional ``accept(point) -> bool``, asked of every target the
        exploration is about to record (e.g. still reachable by a changed body). A
        refused step is not taken: the target waits one iteration and every joint
        draws a new command, so the exploration bounces off the refused region as off
        a joint limit. The start must be accepted.
    :param accept_posture: optional ``accept_posture(theta) -> bool``, asked of every
        posture the exploration is about to take (e.g. within a lab's workspace); a
        refused one is refused as ``accept`` refuses a target.
    :return: a :class:`ContinuousTask`.
    :raises ValueError: for bad sizes or a refused start.
    """
    n_iterations, n_stops = int(n_iterations), int(n_stops)
    if n_stops < 1 or n_iterations < 2 * n_stops:
        raise ValueError(f'need n_stops >= 1 and n_iterations >= 2 n_stops, got '
                         f'{n_iterations} iterations and {n_stops} stops')
    if not 0.0 < hold_fraction < 1.0:
        raise ValueError(f'hold_fraction must be in (0, 1), got {hold_fraction}')
    explorer = RandomBabbling(body.space, rng, babbling)
    theta = body.mid_posture() if start_posture is None else np.asarray(start_posture, float)
    start = theta.copy()
    x = body.forward(theta)
    if accept is not None and not accept(x):
        raise ValueError('the start posture is refused by accept')
    if accept_posture is not None and not accept_posture(theta):
        raise ValueError('the start posture is refused by accept_posture')
    bounds = np.round(np.linspace(0, n_iterations, n_stops + 1)).astype(int)
    targets = np.empty((n_iterations, body.space.n_sensors))
    stop_start = np.empty(n_stops, dtype=int)
    stop_postures = np.empty((n_stops, body.n_joints))
    refused = 0
    for c in range(n_stops):
        lo, hi = bounds[c], bounds[c + 1]
        n_move = min(hi - lo - 1, max(1, int(round((1.0 - hold_fraction) * (hi - lo)))))
        for k in range(n_move):
            proposal = body.step(theta, explorer.command(theta))
            x_new = body.forward(proposal)
            if (accept is None or accept(x_new)) and \
                    (accept_posture is None or accept_posture(proposal)):
                theta, x = proposal, x_new
            else:
                refused += 1
                explorer.redraw()
            targets[lo + k] = x
        targets[lo + n_move:hi] = x
        stop_start[c] = lo + n_move
        stop_postures[c] = theta
    task = ContinuousTask(targets, stop_start, bounds[1:] - 1, start, stop_postures)
    task.refused_steps = refused
    return task


class StaticTask:
    """
    Targets reached one at a time from the same posture.

    :param targets: ``(k, m)`` world units.
    :param postures: postures the targets come from, ``(k, n)`` (so they are reachable).
    :param start_posture: ``(n,)``.
    :param max_steps: steps allowed per target.
    """

    def __init__(self, targets, postures, start_posture, max_steps):
        self.targets = np.asarray(targets, dtype=float)
        self.postures = np.asarray(postures, dtype=float)
        self.start_posture = np.asarray(start_posture, dtype=float)
        self.max_steps = int(max_steps)
        if len(self.targets) != len(self.postures):
            raise ValueError('one posture per target')

    @property
    def n_targets(self):
        return len(self.targets)

    def for_body(self, body):
        """Return the task for another body: the same postures, their hand positions."""
        return StaticTask(body.forward(self.postures), self.postures, self.start_posture,
                          self.max_steps)


def make_static_task(body, rng, n_targets=200, max_steps=300, start_posture=None):
    """
    Draw a static reaching task: targets at the hand of uniform random postures.

    :param body: the body (joint limits, ``forward``).
    :param rng: the task's own ``numpy.random.Generator``.
    :param n_targets: number of targets.
    :param max_steps: steps allowed per target.
    :param start_posture: default the mid-range posture.
    """
    if int(n_targets) < 1 or int(max_steps) < 1:
        raise ValueError('n_targets and max_steps must be >= 1')
    postures = rng.uniform(body.space.joint_low, body.space.joint_high,
                           (int(n_targets), body.n_joints))
    start = body.mid_posture() if start_posture is None else np.asarray(start_posture, float)
    return StaticTask(body.forward(postures), postures, start, max_steps)


# -- batch policies -----------------------------------------------------------------


class LoopPolicy:
    """
    A batch policy made of one model per arm, calling ``act`` arm by arm (any model).

    :param models: one model per arm (the same object may serve several arms only if
        it keeps no state between calls).
    """

    stateless = False

    def __init__(self, models):
        self.models = list(models)
        self.n_arms = len(self.models)

    def reset(self):
        for model in self.models:
            model.reset()

    def precompute(self, points):
        """Nothing to prepare."""

    def act(self, arms, theta, x_hand, x_target, target_id):
        return np.array([self.models[a].act(t, x, g)
                         for a, t, x, g in zip(arms, theta, x_hand, x_target)])


def _arm_map(n_snapshots, arms):
    arms = np.arange(n_snapshots) if arms is None else np.asarray(arms, dtype=int)
    if arms.ndim != 1 or (len(arms) and (arms.min() < 0 or arms.max() >= n_snapshots)):
        raise ValueError(f'arms must index the {n_snapshots} snapshots')
    return arms


class _Nearest:
    """L1 nearest prototypes of a fixed set (a scan up to 1024 of them, else a k-d tree)."""

    _SCAN = 1024

    def __init__(self, prototypes):
        self.p = np.ascontiguousarray(prototypes, dtype=float)
        self.tree = None
        if len(self.p) > self._SCAN:
            # Imported here: SciPy's spatial module takes half a second to load, and a
            # node (the reaching task, a controller) never needs it.
            from scipy.spatial import cKDTree
            self.tree = cKDTree(self.p)

    def __len__(self):
        return len(self.p)

    def nearest(self, q):
        """Return the nearest prototype of each query ``(b, d)`` (-1 when empty)."""
        if not len(self.p):
            return np.full(len(q), -1)
        if self.tree is not None:
            return np.asarray(self.tree.query(q, p=1)[1], dtype=int)
        # Ties go to the oldest prototype, as in the SAW's own scan.
        return np.argmin(np.abs(self.p[None, :, :] - q[:, None, :]).sum(axis=2), axis=1)

    def candidates(self, q, k):
        """
        Return the ``k`` nearest prototypes of each query and a bound on all the others.

        :return: ``(index, bound)``: prototype indices ``(b, k)`` in increasing index
            order (-1 pads when there are fewer), and the distance ``(b,)`` of the
            nearest prototype left out (inf when none is).
        """
        b, n = len(q), len(self.p)
        if self.tree is not None and n > k:
            d, i = self.tree.query(q, k=k + 1, p=1)
            return np.sort(i[:, :k], axis=1).astype(int, copy=False), d[:, k].copy()
        index = np.full((b, k), -1)
        bound = np.full(b, np.inf)
        if n == 0:
            return index, bound
        if n <= k:
            index[:, :n] = np.arange(n)
            return index, bound
        d = l1_distances(self.p[None, :, :], q[:, None, :])
        part = np.argpartition(d, k, axis=1)[:, :k + 1]
        # Order the k + 1 nearest by distance, ties by index (the scan's rule).
        dp = np.take_along_axis(d, part, axis=1)
        order = np.lexsort((part, dp), axis=1)
        part = np.take_along_axis(part, order, axis=1)
        bound[:] = d[np.arange(b), part[:, k]]
        index[:] = np.sort(part[:, :k], axis=1)
        return index, bound


class _SnapshotBatch:
    """
    What the batch policies of learned models share: snapshots, and the arm of each.

    :param models: snapshots of one model (not changed); they must share one config.
    :param arms: snapshot index of each arm (default one arm per snapshot).
    :param kind: the model's name, for the error.
    """

    stateless = True

    def __init__(self, models, arms, kind):
        self.models = list(models)
        self.arms = _arm_map(len(self.models), arms)
        self.n_arms = len(self.arms)
        self.space = self.models[0].space
        self.config = self.models[0].config
        if any(m.config != self.config for m in self.models):
            raise ValueError(f'all {kind} snapshots must share one config')

    def reset(self):
        """Nothing to forget."""


class ASBatch(_SnapshotBatch):
    """
    Batched AS: each arm acts as its snapshot of an :class:`AbsoluteStrategy` would.

    The winner for a target depends on the target alone, so :meth:`precompute`
    finds every target's goal for every snapshot in one query.

    :param models: AS snapshots (not changed).
    :param arms: snapshot index of each arm (default one arm per snapshot).
    """

    def __init__(self, models, arms=None):
        super().__init__(models, arms, 'AS')
        self._goals = None

    def precompute(self, points):
        points_n = self.space.normalise_sensors(points)
        goals = np.full((len(self.models), len(points_n), self.space.n_joints), np.nan)
        for s, model in enumerate(self.models):
            if model.n_neurons == 0:
                continue
            k = _Nearest(model.saw.prototypes).nearest(points_n)
            goals[s] = model.associations[k]
        self._goals = goals

    def act(self, arms, theta, x_hand, x_target, target_id):
        goal = self._goals[self.arms[arms], target_id]
        diff = goal - self.space.normalise_joints(theta)
        step = self.space.step_normalised
        with np.errstate(invalid='ignore'):
            move = np.abs(diff) > self.config.deadband * step
        command = np.where(move, np.sign(diff), 0.0)
        if self.config.magnitude == 'adaptive':
            command = command * np.minimum(1.0, np.abs(np.nan_to_num(diff)) / step)
        return command


class NNBatch(_SnapshotBatch):
    """
    Batched nearest-neighbour inverse model: each arm acts as its snapshot would.

    :param models: :class:`~katana_sm.core.nearest_inverse.NearestInverse` snapshots.
    :param arms: snapshot index of each arm (default one arm per snapshot).
    """

    def __init__(self, models, arms=None):
        super().__init__(models, arms, 'NN')
        self._goals = None

    def precompute(self, points):
        self._goals = np.stack([m.goals(points) for m in self.models])

    def act(self, arms, theta, x_hand, x_target, target_id):
        return step_toward(self._goals[self.arms[arms], target_id], theta, self.space.step)


class DSMBatch(_SnapshotBatch):
    """
    Batched DSM: each arm acts as its snapshot of a :class:`DynamicSensoryMotor` would.

    Each arm keeps, per layer, a list of its ``k`` nearest prototypes (L1, normalised
    joints) built at an anchor posture, with the distance of the nearest prototype
    left out. After the arm has moved ``a`` from the anchor, the best listed prototype
    is the winner as long as it is nearer than ``bound - a`` (triangle inequality);
    otherwise the list is built again. Exact, and most steps need no search.

    With ``interpolation=local_linear`` the lists hold ``neighbours + k`` prototypes
    and stay valid while the ``neighbours``-th nearest listed is nearer than
    ``bound - a``; the fit is :func:`~katana_sm.core.dsm.local_linear_laws`, as
    the model's own.

    :param models: DSM snapshots (not changed); they must share one config and reward.
    :param arms: snapshot index of each arm (default one arm per snapshot).
    :param k: length of the candidate lists (beyond the neighbours of a fit).
    """

    def __init__(self, models, arms=None, k=8):
        super().__init__(models, arms, 'DSM')
        self.reward = self.models[0].reward
        self.fit = self.config.interpolation == 'local_linear'
        # How many of the listed prototypes must be proved the nearest.
        self.need = self.config.neighbours if self.fit else 1
        self.k = int(k) + (self.need + 16 if self.fit else 0)
        n, m_dim = self.space.n_joints, self.space.n_sensors
        self._index = [[_Nearest(m.layers[i].prototypes) for i in range(n)]
                       for m in self.models]
        # Per layer, every snapshot's laws (world units per unit command) in one table,
        # each block followed by a zero row that empty layers (winner -1) point to.
        sizes = np.array([[len(m.layers[i]) for i in range(n)] for m in self.models])
        self._offset = np.vstack([np.zeros((1, n), dtype=int),
                                  np.cumsum(sizes + 1, axis=0)])[:-1]
        self._sizes = sizes
        self._laws = [np.vstack([np.vstack([m.laws(i) * self.space.sensor_scale,
                                            np.zeros((1, m_dim))]) for m in self.models])
                      for i in range(n)]
        if self.fit:
            # The fit reads normalised laws, as the model's own does.
            self._laws_n = [np.vstack([np.vstack([m.laws(i), np.zeros((1, m_dim))])
                                       for m in self.models]) for i in range(n)]
        # Prototypes with a far-away row appended for index -1 (never a winner).
        self._protos = [[np.vstack([m.layers[i].prototypes, np.full((1, n), 1e9)])
                         for i in range(n)] for m in self.models]
        self._combos = all_commands(n)
        self._layer_axis = np.arange(n)[None, :, None]
        if self.config.needs_support:
            self._support = [support_tree(m.layers) for m in self.models]
        # Recovery (recover_beyond) gives each arm a state: not a function of the posture.
        self.stateless = not self.config.recover_beyond
        #: Candidate lists built so far (a measure of the search work).
        self.searches = 0
        self.reset()

    def reset(self):
        n = self.space.n_joints
        self.recovering = np.zeros(self.n_arms, dtype=bool)
        self._cand = np.full((self.n_arms, n, self.k), -1)
        self._cand_p = np.full((self.n_arms, n, self.k, n), 1e9)
        self._anchor = np.zeros((self.n_arms, n, n))
        self._bound = np.full((self.n_arms, n), -np.inf)  # forces a first build

    def precompute(self, points):
        """Nothing to prepare."""

    def _rebuild(self, arms, layer, theta_n):
        snaps = self.arms[arms]
        for s in np.unique(snaps):
            sel = snaps == s
            rows = arms[sel]
            index, bound = self._index[s][layer].candidates(theta_n[sel], self.k)
            self._cand[rows, layer] = index
            self._cand_p[rows, layer] = self._protos[s][layer][index]
            self._anchor[rows, layer] = theta_n[sel]
            self._bound[rows, layer] = bound
            self.searches += len(rows)

    def _nearest_listed(self, arms, theta_n):
        """Order each list by distance then index; return ``(order, distances)``."""
        d = l1_distances(self._cand_p[arms], theta_n[:, None, None, :])
        if self.need == 1:
            # Candidates are in index order: argmin's first of equals is the oldest.
            return np.argmin(d, axis=2)[..., None], d
        # The lists are in index order, so a stable sort sends ties to the oldest.
        return np.argsort(d, axis=-1, kind='stable')[..., :self.need], d

    def neighbours(self, arms, theta_n):
        """
        Return the nearest prototypes of every layer for arms ``arms`` at ``theta_n``.

        :return: ``(index, distance, order)``, ``(b, n, need)`` each, nearest first
            (ties to the oldest); index -1 and distance NaN where a layer holds fewer;
            ``order`` is each one's place in the arm's candidate list.
        """
        order, d = self._nearest_listed(arms, theta_n)
        # Indexing by (arm, layer, place) directly, as np.take_along_axis would, cheaper.
        here, layers = np.arange(len(arms))[:, None, None], self._layer_axis
        d_need = d[here, layers, order[..., -1:]][..., 0]
        moved = np.abs(self._anchor[arms] - theta_n[:, None, :]).sum(axis=2)
        stale = ~(d_need < self._bound[arms] - moved - 1e-12)
        if np.any(stale):
            for i in range(self.space.n_joints):
                rows = np.flatnonzero(stale[:, i])
                if len(rows):
                    self._rebuild(arms[rows], i, theta_n[rows])
            # A list built here holds the nearest. Only the arms with a new list are
            # ordered again: the others' rows would come out the same.
            redo = np.flatnonzero(stale.any(axis=1))
            order[redo], d[redo] = self._nearest_listed(arms[redo], theta_n[redo])
        index = self._cand[arms[:, None, None], layers, order]
        dist = np.where(index >= 0, d[here, layers, order], np.nan)
        return index, dist, order

    def winners(self, arms, theta_n):
        """Return the winner of every layer for arms ``arms`` at ``theta_n``, ``(b, n)``."""
        return self.neighbours(arms, theta_n)[0][..., 0]

    def _fitted_moves(self, arms, theta_n):
        """Return the ``local_linear`` laws (world units per unit command), ``(b, n, m)``."""
        index, dist, order = self.neighbours(arms, theta_n)
        protos = self._cand_p[arms[:, None, None], self._layer_axis, order]  # (b, n, k, n)
        snaps = self.arms[arms]
        b, n = theta_n.shape
        m, k = self.space.n_sensors, self.need
        laws = np.empty((b, n, k, m))
        for i in range(n):
            rows = self._offset[snaps, i][:, None] + np.where(
                index[:, i] >= 0, index[:, i], self._sizes[snaps, i][:, None])
            laws[:, i] = self._laws_n[i][rows]
        # All layers of all arms in one fit.
        moves = local_linear_laws(protos.reshape(b * n, k, n), laws.reshape(b * n, k, m),
                                  dist.reshape(b * n, k), np.repeat(theta_n, n, axis=0),
                                  self.config.bandwidth, self.config.ridge)
        return moves.reshape(b, n, m) * self.space.sensor_scale

    def act(self, arms, theta, x_hand, x_target, target_id):
        space = self.space
        theta_n = space.normalise_joints(theta)
        if self.fit:
            moves = self._fitted_moves(arms, theta_n)
        else:
            winners = self.winners(arms, theta_n)
            snaps = self.arms[arms]
            rows = self._offset[snaps] + np.where(winners >= 0, winners, self._sizes[snaps])
            moves = np.stack([law[rows[:, i]] for i, law in enumerate(self._laws)], axis=1)
        cfg = self.config
        allowed = penalty = None
        if cfg.respect_limits:
            allowed = limit_checker(theta_n, space.step_normalised, cfg.select)
        if cfg.support_radius:
            allowed = both(allowed, support_checker(
                theta_n, space.step_normalised, cfg.select, self._support_distance(arms),
                cfg.support_radius))
        if cfg.posture_weight or cfg.recover_beyond:
            distance = self._support_distance(arms)
            weights = np.full(len(arms), cfg.posture_weight)
            if cfg.recover_beyond:
                self.recovering[arms] = recovery_state(distance(theta_n),
                                                       self.recovering[arms], cfg)
                weights[self.recovering[arms]] = RECOVERY_WEIGHT
            penalty = posture_penalty(theta_n, space.step_normalised, cfg.select, distance,
                                      weights)
        # The hand as DSM.act takes it, in world units as seen: a round trip through the
        # sensor normalisation changes its last bits, which decide near-ties between
        # commands.
        return choose_commands(moves, np.asarray(x_hand, dtype=float), x_target, cfg.select,
                               self.reward, allowed, cfg.magnitude, self._combos, penalty)

    def _support_distance(self, arms):
        """Return ``distance(points)`` for arms ``arms``: each to its own snapshot's."""
        snaps = self.arms[arms]

        def distance(points):
            out = np.empty(points.shape[:-1])
            for s in np.unique(snaps):
                sel = snaps == s
                out[sel] = nearest_l1(self._support[s], points[sel])
            return out
        return distance


class OracleBatch:
    """
    Batched oracle: every arm picks as :class:`~katana_sm.core.oracle.Oracle` does.

    :param oracle: the oracle (its body and config).
    :param n_arms: number of arms.
    """

    stateless = True

    def __init__(self, oracle, n_arms):
        self.oracle = oracle
        self.n_arms = int(n_arms)

    def reset(self):
        """Nothing to forget."""

    def precompute(self, points):
        """Nothing to prepare."""

    def act(self, arms, theta, x_hand, x_target, target_id):
        oracle = self.oracle
        allowed = None
        if oracle.config.respect_limits:
            allowed = limit_checker(oracle.space.normalise_joints(theta),
                                    oracle.space.step_normalised, oracle.config.select)
        return choose_commands(oracle.moves(theta), x_hand, x_target, oracle.config.select,
                               oracle.reward, allowed, oracle.config.magnitude,
                               oracle._combos)


class RLBatch:
    """
    Batched RL: independent within-trial learners, one per arm.

    The arms are split into groups, each drawing its noise from its own generator
    (arm by arm, in order), so a group's results do not depend on the other groups;
    a group of one arm draws exactly what
    :class:`~katana_sm.core.reinforcement.ReinforcementStrategy` would with the same
    generator.

    :param space: the sensorimotor space.
    :param config: an :class:`~katana_sm.core.reinforcement.RLConfig`.
    :param rngs: a ``numpy.random.Generator`` or a list of them, one per group.
    :param arms: group index of each arm (default one arm per generator).
    """

    stateless = False

    def __init__(self, space, config, rngs, arms=None):
        rngs = [rngs] if isinstance(rngs, np.random.Generator) else list(rngs)
        if not rngs or not all(isinstance(r, np.random.Generator) for r in rngs):
            raise TypeError('rngs must be numpy.random.Generator objects')
        self.space, self.config, self.rngs = space, config, rngs
        self.arms = _arm_map(len(rngs), arms)
        self.n_arms = len(self.arms)
        self._groups = [np.flatnonzero(self.arms == g) for g in range(len(rngs))]
        self.reset()

    def reset(self):
        n = self.space.n_joints
        self.weights = np.zeros((self.n_arms, n))
        self._prev_distance = np.full(self.n_arms, np.nan)
        self._prev_progress = np.full(self.n_arms, np.nan)
        self._prev_command = np.zeros((self.n_arms, n))

    def forget(self, arms):
        """Start the trials of ``arms`` afresh, as :meth:`reset` does for all."""
        self.weights[arms] = 0.0
        self._prev_distance[arms] = np.nan
        self._prev_progress[arms] = np.nan
        self._prev_command[arms] = 0.0

    def precompute(self, points):
        """Nothing to prepare."""

    def _noise(self, arms):
        n = self.space.n_joints
        full = len(arms) == self.n_arms and np.array_equal(arms, np.arange(self.n_arms))
        noise = np.empty((self.n_arms if full else len(arms), n))
        half = self.config.noise
        if full:
            for g, members in enumerate(self._groups):
                if len(members):
                    noise[members] = self.rngs[g].uniform(-half, half, (len(members), n))
            return noise
        for j, a in enumerate(arms):
            noise[j] = self.rngs[self.arms[a]].uniform(-half, half, n)
        return noise

    def act(self, arms, theta, x_hand, x_target, target_id):
        cfg = self.config
        distance = np.linalg.norm(np.asarray(x_target, float) - np.asarray(x_hand, float),
                                  axis=1)
        prev = self._prev_distance[arms]
        seen = ~np.isnan(prev)
        progress = prev - distance  # eq. 9
        if cfg.reward == 'progress':
            signal = progress
        else:
            prev_progress = self._prev_progress[arms]
            signal = np.where(np.isnan(prev_progress), 0.0, progress - prev_progress)
        signal = np.where(seen, signal, 0.0)
        self.weights[arms] += cfg.learning_rate * self._prev_command[arms] * signal[:, None]
        self._prev_progress[arms] = np.where(seen, progress, self._prev_progress[arms])
        self._prev_distance[arms] = distance
        u = self.weights[arms] + self._noise(arms)
        tau = cfg.threshold
        command = np.where(u > tau, 1.0, np.where(u < -tau, -1.0, 0.0))  # eq. 5
        self._prev_command[arms] = command
        return command


def batch_policy(models, arms=None, rng=None, n_arms=None):
    """
    Return the fastest batch policy for snapshots of one model class.

    :param models: snapshots of one model (AS, DSM), or one RL or oracle model.
    :param arms: snapshot index per arm (AS and DSM; default one arm per snapshot).
    :param rng: RL's generator (default the model's).
    :param n_arms: number of arms for RL and the oracle (default ``len(arms)`` or 1).
    :return: a batch policy; models of other classes get a :class:`LoopPolicy`, which
        requires one model per arm.
    """
    models = list(models)
    first = models[0]
    kind = type(first)
    if kind is AbsoluteStrategy and all(type(m) is kind for m in models):
        return ASBatch(models, arms)
    if kind is DynamicSensoryMotor and all(type(m) is kind for m in models):
        return DSMBatch(models, arms)
    if kind is NearestInverse and all(type(m) is kind for m in models):
        return NNBatch(models, arms)
    count = n_arms if n_arms is not None else (len(arms) if arms is not None else len(models))
    if kind is ReinforcementStrategy and len(models) == 1:
        return RLBatch(first.space, first.config, rng if rng is not None else first.rng,
                       np.zeros(count, dtype=int))
    if kind is Oracle and len(models) == 1:
        return OracleBatch(first, count)
    if arms is not None:
        models = [models[a] for a in _arm_map(len(models), arms)]
    return LoopPolicy(models)


# -- runners ------------------------------------------------------------------------


def run_continuous_batch(policy, body, task, measure='stop_end', return_distances=False):
    """
    Run the continuous task for every arm of a batch policy (learning off).

    Every arm starts from the task's start posture. At iteration ``t`` each arm sees
    its hand and the target ``targets[t]``, the distance is recorded, the policy
    commands and the body moves.

    :return: per-stop errors ``(b, s)`` (world units); with ``return_distances`` also
        the distance at every iteration ``(b, t)``.
    """
    idx = task.measure_indices(measure)
    b = policy.n_arms
    theta = np.repeat(task.start_posture[None, :], b, axis=0)
    arms = np.arange(b)
    policy.reset()
    policy.precompute(task.targets)
    distances = np.empty((b, task.n_iterations))
    ids = np.zeros(b, dtype=int)
    for t in range(task.n_iterations):
        x = body.forward(theta)
        target = np.broadcast_to(task.targets[t], x.shape)
        distances[:, t] = np.linalg.norm(x - target, axis=1)
        ids[:] = t
        theta = body.step(theta, policy.act(arms, theta, x, target, ids))
    errors = distances[:, idx]
    return (errors, distances) if return_distances else errors


def run_continuous(model, body, task, measure='stop_end'):
    """Run the continuous task with one model (learning off); return per-stop errors."""
    return run_continuous_batch(LoopPolicy([model]), body, task, measure)[0]


def run_static_batch(policy, body, task):
    """
    Run the static task, one arm per target, all in lock-step (learning off).

    A stateless policy's command depends on the posture alone, so an arm whose posture
    repeats is on a cycle for good: a fixed point (all-zero command) or a two-step
    oscillation (back to the posture of two steps ago, bit for bit). Such arms are not
    computed again; their posture at ``max_steps`` is read off the cycle, exactly.

    :param policy: a batch policy with ``task.n_targets`` arms; arm ``k`` reaches
        target ``k``.
    :return: final hand-target distances, ``(k,)`` (world units).
    """
    k = task.n_targets
    if policy.n_arms != k:
        raise ValueError(f'the policy has {policy.n_arms} arms for {k} targets')
    theta = np.repeat(task.start_posture[None, :], k, axis=0)
    earlier = np.full_like(theta, np.nan)  # the posture before theta
    policy.reset()
    policy.precompute(task.targets)
    active = np.arange(k)
    for step in range(1, task.max_steps + 1):
        if not len(active):
            break
        th = theta[active]
        command = policy.act(active, th, body.forward(th), task.targets[active], active)
        new = body.step(th, command)
        theta[active] = new
        if policy.stateless:
            still = np.all(command == 0.0, axis=1)
            # Back where it was two steps ago: it swings between th and new for good.
            swing = ~still & np.all(new == earlier[active], axis=1)
            if (task.max_steps - step) % 2 == 1:
                theta[active[swing]] = th[swing]
            earlier[active] = th
            active = active[~(still | swing)]
    return np.linalg.norm(body.forward(theta) - task.targets, axis=1)


def run_static(model, body, task):
    """
    Run the static task with one model, target after target (``reset`` before each).

    :return: final hand-target distances, ``(k,)``.
    """
    errors = np.empty(task.n_targets)
    for j, target in enumerate(task.targets):
        model.reset()
        theta = task.start_posture.copy()
        for _ in range(task.max_steps):
            theta = body.step(theta, model.act(theta, body.forward(theta), target))
        errors[j] = np.linalg.norm(body.forward(theta) - target)
    return errors
