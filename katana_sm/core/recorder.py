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
Reaching metrics from streams: what the live recorder and the bag analysis share.

Feed it, in any order that respects each stream's own order, the hand position
of each arm (stamped), the task's events (an evaluation starts, a stop ends at
a stamp with a target, the evaluation ends) and each model's neuron count; it
returns one row per evaluation and model: the errors at the stops, their mean,
median and 90th percentile, and the neurons.

A stop is measured with each arm's hand sample **nearest the stop's stamp**, among
the samples received before the evaluation ends, if it lies within
``tolerance_s`` of it. A stop that falls in a gap of an arm's stream (a process
that the scheduler held back for a few periods publishes nothing meanwhile) is
measured with the hand **interpolated linearly** between the samples on either
side of it, as tf2 interpolates a transform, if they are at most ``max_gap_s``
apart; the row counts such stops (``bridged``). Otherwise the stop counts as
missing, and the row says how far the nearest samples were. In lock-step every
stamp is the simulated time of one arm step, so the nearest sample is the one of
the same stamp; in real time the stop carries the conductor's clock and the hand
the arm's (or the tracker's), which never coincide: both are the ROS time the
nodes stamp with (simulated time under ``use_sim_time``). As each arm's samples
arrive in stamp order, a stop is settled for an arm as soon as one of its samples
at or after the stop's stamp has arrived, or, for an arm that has gone quiet, once
the evaluation has ended and any arm's samples are :data:`SETTLE_S` past its last
stop: an arm whose stream the recorder matched late (its transient-local history
comes in a burst, lock-step's simulated time running far ahead meanwhile) still
has its first stops measured, and the rows come no later for an arm that is dead,
since they wait for the last stop anyway. An evaluation's rows come out when
it has ended and all its stops are settled (so a hand sample that arrives after the
end event, from a loaded arm, still counts), and at the latest when the next
evaluation starts or :meth:`StopRecorder.flush` is called. The live recorder and
the bag analysis apply this same rule to the same messages in the same order, so
they give the same rows.
"""

import bisect

import numpy as np

#: Default largest distance (s) between a stop's stamp and the hand sample that
#: measures it: five periods of the default 100 Hz arm, three of a 30 Hz camera.
DEFAULT_TOLERANCE_S = 0.05
#: Default widest gap (s) in an arm's hand stream across which a stop is measured by
#: interpolation: 25 periods of a 50 Hz arm, 15 frames of a 30 Hz camera.
DEFAULT_MAX_GAP_S = 0.5
#: An arm whose samples stay this far (s of stamps) behind the others' past an ended
#: evaluation's last stop is given up on for that evaluation.
SETTLE_S = 1.0


class StopRecorder:
    """
    Pair each stop's target with every arm's hand sample nearest the stop's stamp.

    :param arms: arm names (e.g. ``['AS', 'DSM', 'RL']``).
    :param history: hand samples kept per arm (a stop event may arrive before
        or after the hand it refers to).
    :param tolerance_s: largest distance (s) between a stop's stamp and the hand
        sample that measures it; 0 asks for the same stamp.
    :param max_gap_s: widest gap (s) between the samples on either side of a stop
        with none within the tolerance across which the hand is interpolated; 0 never.
    """

    def __init__(self, arms, history=4096, tolerance_s=DEFAULT_TOLERANCE_S,
                 max_gap_s=DEFAULT_MAX_GAP_S):
        if not tolerance_s >= 0:
            raise ValueError(f'tolerance_s must be >= 0, got {tolerance_s!r}')
        if not max_gap_s >= 0:
            raise ValueError(f'max_gap_s must be >= 0, got {max_gap_s!r}')
        self.arms = list(arms)
        self.history = int(history)
        self.tolerance_ns = int(round(float(tolerance_s) * 1e9))
        self.max_gap_ns = int(round(float(max_gap_s) * 1e9))
        self._stamps = {a: [] for a in self.arms}   # sorted
        self._hands = {a: {} for a in self.arms}    # stamp -> xyz
        self._neurons = dict.fromkeys(self.arms, 0)
        self._eval = None
        self._waiting = []
        self._ended = []
        self._newest = None
        self.rows = []

    def hand(self, arm, stamp_ns, xyz):
        """
        Record ``arm``'s hand at ``stamp_ns``.

        :return: the rows of evaluations this sample completed (usually ``[]``).
        """
        if arm not in self._hands:
            return
        stamp = int(stamp_ns)
        hands, stamps = self._hands[arm], self._stamps[arm]
        if stamp not in hands:
            bisect.insort(stamps, stamp)
        hands[stamp] = np.asarray(xyz, dtype=float)
        if len(stamps) > self.history:
            for old in stamps[:len(stamps) - self.history]:
                del hands[old]
            del stamps[:len(stamps) - self.history]
        self._newest = stamp if self._newest is None else max(self._newest, stamp)
        self._resolve()
        return self._collect()

    def neurons(self, arm, count):
        """Record the latest neuron count reported by ``arm``'s model."""
        if arm in self._neurons:
            self._neurons[arm] = int(count)

    def start(self, step, tool, label=''):
        """
        Start an evaluation after ``step`` babbling steps (``tool``: with the tool).

        :return: the rows of the evaluations still open, which this closes.
        """
        rows = self.flush()
        self._eval = {'step': int(step), 'tool': bool(tool), 'label': label,
                      'errors': {a: {} for a in self.arms}, 'stops': 0,
                      'last_stop_ns': None, 'ended': False,
                      'bridged': dict.fromkeys(self.arms, 0),
                      'gaps': {a: [] for a in self.arms}}
        return rows

    def stop(self, stamp_ns, target):
        """End a stop at ``stamp_ns``, the target being at ``target``."""
        if self._eval is None:
            return
        index = self._eval['stops']
        self._eval['stops'] += 1
        last = self._eval['last_stop_ns']
        self._eval['last_stop_ns'] = int(stamp_ns) if last is None else max(last, int(stamp_ns))
        self._waiting.append({'index': index, 'stamp': int(stamp_ns), 'done': set(),
                              'target': np.asarray(target, dtype=float), 'eval': self._eval})
        self._resolve()

    def _neighbours(self, arm, stamp_ns):
        """
        Return ``(before, after)``: ``arm``'s samples on either side of ``stamp_ns``.

        ``before`` is the last received before the stamp, ``after`` the first at or after
        it (so no later sample can be nearer once it has arrived); None where there is none.
        """
        stamps = self._stamps[arm]
        i = bisect.bisect_left(stamps, stamp_ns)
        return stamps[i - 1] if i > 0 else None, stamps[i] if i < len(stamps) else None

    def _hand_at(self, arm, stamp_ns, before, after):
        """
        Return ``(hand, bridged)``: ``arm``'s hand at ``stamp_ns`` from its neighbours.

        The neighbour nearer the stamp if it lies within the tolerance (of two as near,
        the earlier); otherwise the hand interpolated between them if they are at most
        ``max_gap_s`` apart (``bridged``); otherwise None.
        """
        near = [t for t in (before, after)
                if t is not None and abs(t - stamp_ns) <= self.tolerance_ns]
        if near:
            return self._hands[arm][min(near, key=lambda t: (abs(t - stamp_ns), t))], False
        if before is None or after is None or after - before > self.max_gap_ns:
            return None, False
        w = (stamp_ns - before) / (after - before)
        return (1.0 - w) * self._hands[arm][before] + w * self._hands[arm][after], True

    def _measure(self, stop, arm, final):
        """Measure ``stop`` on ``arm`` if its sample is settled (or ``final``); return if done."""
        stamp = stop['stamp']
        before, after = self._neighbours(arm, stamp)
        ev = stop['eval']
        given_up = ev['ended'] and self._newest is not None and \
            self._newest > ev['last_stop_ns'] + self.tolerance_ns + int(SETTLE_S * 1e9)
        if not (after is not None or final or given_up):
            return False
        hand, bridged = self._hand_at(arm, stamp, before, after)
        if hand is None:
            ev['gaps'][arm].append((stop['index'],
                                    None if before is None else (stamp - before) * 1e-9,
                                    None if after is None else (after - stamp) * 1e-9))
        else:
            ev['errors'][arm][stop['index']] = float(np.linalg.norm(hand - stop['target']))
            ev['bridged'][arm] += bridged
        stop['done'].add(arm)
        return True

    def _resolve(self, final=False):
        still = []
        for stop in self._waiting:
            for arm in self.arms:
                if arm not in stop['done']:
                    self._measure(stop, arm, final)
            if len(stop['done']) < len(self.arms):
                still.append(stop)
        self._waiting = still

    def end(self):
        """
        End the evaluation; return the rows (one per arm) of those now complete.

        An evaluation is complete once each of its stops is settled on every arm; its
        rows are returned then, by this call, by :meth:`hand`, :meth:`start` or
        :meth:`flush`, and kept in :attr:`rows`. A stop with no hand sample within the
        tolerance and none to interpolate between counts as missing (``missing`` in the
        row; ``gaps`` gives, for each, its index and how far (s) the samples before and
        after it were, None where there was none); ``bridged`` counts the stops
        measured by interpolation.
        """
        ev, self._eval = self._eval, None
        if ev is None:
            return []
        ev['ended'] = True
        # No model learns while reaching, so the count reported last is the count of
        # the whole evaluation; at its start a controller's report may still be on
        # its way (it comes from another publisher than the task's start event).
        ev['neurons'] = dict(self._neurons)
        self._ended.append(ev)
        return self._collect()

    def flush(self):
        """Settle every stop of the ended evaluations with what has arrived; return their rows."""
        if self._ended:
            open_eval = [w for w in self._waiting if w['eval'] is self._eval]
            self._waiting = [w for w in self._waiting if w['eval'] is not self._eval]
            self._resolve(final=True)
            self._waiting = open_eval
        return self._collect()

    def _collect(self):
        """Return (and keep) the rows of the ended evaluations complete, in order."""
        rows = []
        pending = {id(w['eval']) for w in self._waiting}
        while self._ended and id(self._ended[0]) not in pending:
            rows += self._rows(self._ended.pop(0))
        self.rows.extend(rows)
        return rows

    def _rows(self, ev):
        rows = []
        for arm in self.arms:
            measured = ev['errors'][arm]
            errors = np.asarray([measured[i] for i in sorted(measured)])
            row = {'step': ev['step'], 'tool': ev['tool'], 'model': arm,
                   'stops': ev['stops'], 'missing': ev['stops'] - len(errors),
                   'bridged': ev['bridged'][arm], 'gaps': list(ev['gaps'][arm]),
                   'neurons': ev['neurons'].get(arm, 0)}
            if errors.size:
                row.update(mean_m=float(errors.mean()), median_m=float(np.median(errors)),
                           p90_m=float(np.percentile(errors, 90)))
            else:
                row.update(mean_m=None, median_m=None, p90_m=None)
            row['errors_m'] = errors.tolist()
            rows.append(row)
        return rows
