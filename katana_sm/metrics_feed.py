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
A reaching experiment's messages into a :class:`~katana_sm.core.recorder.StopRecorder`.

The one piece the live ``metrics_recorder`` node and the bag analysis share, so that
they compute the same numbers from the same messages: each arm's ``hand_position``,
each controller's ``metrics`` (its neuron count and model name) and the reaching
task's ``/experiment/events``. A stop is measured with each arm's hand sample nearest
its stamp within ``tolerance_s``, or interpolated across a gap of at most
``max_gap_s`` in the arm's stream (:class:`~katana_sm.core.recorder.StopRecorder`),
live and in a bag alike.
"""

from katana_sm.core.recorder import DEFAULT_MAX_GAP_S, DEFAULT_TOLERANCE_S, StopRecorder
from katana_sm.core.strategies import by_namespace
from katana_sm.ros.messages import BadMessage, read_diagnostics, read_point, stamp_ns
import numpy as np

#: The recorder's row, in the column order of its CSV (the live one and the bag's).
CSV_FIELDS = ('step', 'tool', 'model', 'stops', 'missing', 'bridged', 'neurons', 'mean_m',
              'median_m', 'p90_m')


class MetricsFeed:
    """
    Feed messages to a stop recorder; rows come out when an evaluation ends.

    :param arms: arm namespaces, e.g. ``('/as', '/dsm', '/rl')``.
    :param tolerance_s: largest distance (s) between a stop's stamp and the hand
        sample that measures it.
    :param max_gap_s: widest gap (s) in an arm's stream across which a stop is
        measured by interpolation (0: never).
    """

    def __init__(self, arms, tolerance_s=DEFAULT_TOLERANCE_S, max_gap_s=DEFAULT_MAX_GAP_S):
        self.arms = [a.rstrip('/') for a in arms]
        # Until its controller reports, an arm is named by the strategy of its namespace.
        self.models = {arm: _model_of(arm) for arm in self.arms}
        self.recorder = StopRecorder(self.arms, tolerance_s=tolerance_s, max_gap_s=max_gap_s)
        #: ``(step, tool)`` of an evaluation that started and has not ended, or None.
        self.open_evaluation = None

    def hand(self, arm, msg):
        """
        Take a ``geometry_msgs/PointStamped`` hand of ``arm``.

        :return: the rows of evaluations this sample completed (usually ``[]``).
        :raises BadMessage: for a malformed message.
        """
        return self._named(self.recorder.hand(arm, stamp_ns(msg.header),
                                              read_point(msg, 'hand_position')))

    def flush(self):
        """Return the rows of ended evaluations whose last hands never came (at the end)."""
        return self._named(self.recorder.flush())

    def _named(self, rows):
        for row in rows:
            row['model'] = self.models.get(row['model'], row['model'])
        return rows

    def metrics(self, arm, msg):
        """
        Take a controller's ``metrics`` (``diagnostic_msgs/DiagnosticArray``).

        Its neuron count counts for an evaluation only when reported while reaching (no
        model learns then; a report without a ``phase`` counts too): a report from the
        babbling that follows may overtake the task's end event, from another publisher.
        """
        for name, values in read_diagnostics(msg).items():
            if 'neurons' in values:
                self.models[arm] = name
                if values.get('phase', 'reach') == 'reach':
                    self.recorder.neurons(arm, int(values['neurons']))

    def event(self, msg):
        """
        Take a reaching task's event; return the rows of evaluations it completed.

        :return: one row per model and evaluation (named as the controllers report), or
            ``[]``; an evaluation's rows come once its hands have passed its last stop.
        :raises BadMessage: for a malformed event.
        """
        events = read_diagnostics(msg).get('reaching_task')
        if not events:
            return []
        kind = events.get('event')
        try:
            if kind == 'start':
                self.open_evaluation = (int(events['step']), events['tool'] == 'True')
                return self._named(self.recorder.start(*self.open_evaluation))
            elif kind == 'stop':
                target = np.array([float(events[k]) for k in ('x', 'y', 'z')])
                self.recorder.stop(int(events['stamp_ns']), target)
            elif kind == 'end':
                rows = self.recorder.end()
                self.open_evaluation = None
                return self._named(rows)
        except (KeyError, ValueError) as err:
            raise BadMessage(f'malformed event {events}: {err}') from None
        return []


def _model_of(arm):
    """Return the strategy's name for an arm namespace, else the namespace in capitals."""
    found = by_namespace(arm) if arm.strip('/') else None
    return found.name if found is not None else (arm.strip('/').upper() or arm)
