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
"""

import numpy as np


class StopRecorder:
    """
    Pair each stop's target with every arm's hand at the stop's stamp.

    :param arms: arm names (e.g. ``['AS', 'DSM', 'RL']``).
    :param history: hand samples kept per arm (a stop event may arrive before
        or after the hand it refers to).
    """

    def __init__(self, arms, history=4096):
        self.arms = list(arms)
        self.history = int(history)
        self._hands = {a: {} for a in self.arms}
        self._neurons = dict.fromkeys(self.arms, 0)
        self._eval = None
        self._waiting = []
        self.rows = []

    def hand(self, arm, stamp_ns, xyz):
        """Record ``arm``'s hand at ``stamp_ns``."""
        if arm not in self._hands:
            return
        hands = self._hands[arm]
        hands[int(stamp_ns)] = np.asarray(xyz, dtype=float)
        if len(hands) > self.history:
            for key in sorted(hands)[:len(hands) - self.history]:
                del hands[key]
        self._resolve()

    def neurons(self, arm, count):
        """Record the latest neuron count reported by ``arm``'s model."""
        if arm in self._neurons:
            self._neurons[arm] = int(count)

    def start(self, step, tool, label=''):
        """Start an evaluation after ``step`` babbling steps (``tool``: with the tool)."""
        self._eval = {'step': int(step), 'tool': bool(tool), 'label': label,
                      'errors': {a: {} for a in self.arms}, 'stops': 0}

    def stop(self, stamp_ns, target):
        """End a stop at ``stamp_ns``, the target being at ``target``."""
        if self._eval is None:
            return
        index = self._eval['stops']
        self._eval['stops'] += 1
        self._waiting.append({'index': index, 'stamp': int(stamp_ns), 'done': set(),
                              'target': np.asarray(target, dtype=float), 'eval': self._eval})
        self._resolve()

    def _resolve(self):
        still = []
        for stop in self._waiting:
            for arm in self.arms:
                hand = self._hands[arm].get(stop['stamp'])
                if arm not in stop['done'] and hand is not None:
                    stop['eval']['errors'][arm][stop['index']] = float(
                        np.linalg.norm(hand - stop['target']))
                    stop['done'].add(arm)
            if len(stop['done']) < len(self.arms):
                still.append(stop)
        self._waiting = still

    def end(self):
        """
        End the evaluation; return its rows (one per arm), also kept in :attr:`rows`.

        A stop whose hand never arrived counts as missing (``missing`` in the row).
        """
        ev, self._eval = self._eval, None
        if ev is None:
            return []
        # No model learns while reaching, so the count reported last is the count of
        # the whole evaluation; at its start a controller's report may still be on
        # its way (it comes from another publisher than the task's start event).
        ev['neurons'] = dict(self._neurons)
        self._waiting = [w for w in self._waiting if w['eval'] is not ev]
        rows = []
        for arm in self.arms:
            measured = ev['errors'][arm]
            errors = np.asarray([measured[i] for i in sorted(measured)])
            row = {'step': ev['step'], 'tool': ev['tool'], 'model': arm,
                   'stops': ev['stops'], 'missing': ev['stops'] - len(errors),
                   'neurons': ev['neurons'].get(arm, 0)}
            if errors.size:
                row.update(mean_m=float(errors.mean()), median_m=float(np.median(errors)),
                           p90_m=float(np.percentile(errors, 90)))
            else:
                row.update(mean_m=None, median_m=None, p90_m=None)
            row['errors_m'] = errors.tolist()
            rows.append(row)
        self.rows.extend(rows)
        return rows
