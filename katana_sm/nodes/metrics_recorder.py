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
``metrics_recorder``: the reaching error at each target stop, per model, live.

It listens to ``/experiment/events`` (evaluation start, stop ends, evaluation
end), to each arm's ``hand_position`` and to each controller's ``metrics``
(its neuron count, as reported while reaching), pairs every stop's target with
every arm's hand sample nearest the stop's stamp, within ``stop_tolerance_s``
(the same stamp in lock-step; in real time the stop and the hand carry different
nodes' clocks), or
interpolated across a gap of at most ``stop_max_gap_s`` in the arm's stream (a
loaded machine holds an arm's process back for a few periods now and then),
with :class:`katana_sm.metrics_feed.MetricsFeed`, shared with the bag analysis,
and when an evaluation has ended and every arm's hand has passed its last stop
appends one row per model to ``csv_path`` and publishes the rows on ``metrics``
(``diagnostic_msgs/DiagnosticArray``); at shutdown it writes what still waits. A
stop left missing is logged with how far the arm's samples on either side were.

It reads ``/experiment/events`` transient local, as the reaching task sends them (its
last 1000), so that a recorder whose reader the task's writer matched late (a loaded
machine) still gets the events sent before; an events publisher that is not transient
local (not ours) does not match it. ``durable_hands: true`` (the simulated graphs')
subscribes to the hands transient local, so that the samples an arm sent before it had
discovered the recorder still come (``arm_sim`` keeps its last 1000); each hand's
publisher must then be transient local too, or the two do not match: a tracker's, on
a real arm, usually is not.
"""

import csv
import os

from katana_sm.core.config import check_range
from katana_sm.core.recorder import DEFAULT_MAX_GAP_S, DEFAULT_TOLERANCE_S
from katana_sm.core.strategies import STRATEGIES
from katana_sm.metrics_feed import CSV_FIELDS, MetricsFeed
from katana_sm.ros.interface import Node, run
from katana_sm.ros.messages import BadMessage, make_diagnostics
import numpy as np


class MetricsRecorder(Node):
    """The live recorder node."""

    def __init__(self):
        super().__init__('metrics_recorder')
        p = self.declare_parameters({'arms': [s.namespace for s in STRATEGIES],
                                     'csv_path': 'metrics.csv',
                                     'stop_tolerance_s': DEFAULT_TOLERANCE_S,
                                     'stop_max_gap_s': DEFAULT_MAX_GAP_S,
                                     'durable_hands': False})
        check_range('stop_tolerance_s', p['stop_tolerance_s'], 0.0, 3600.0)
        check_range('stop_max_gap_s', p['stop_max_gap_s'], 0.0, 3600.0)
        self.check_parameters()  # before csv_path is truncated: a typo must not cost results
        self.params = p
        self.feed = MetricsFeed(p['arms'], p['stop_tolerance_s'], p['stop_max_gap_s'])
        self.arms = self.feed.arms
        self.pub = self.create_publisher('diagnostic_msgs/msg/DiagnosticArray', 'metrics')
        # The task's events are transient local: read so, a late match loses none.
        self.create_subscription('diagnostic_msgs/msg/DiagnosticArray', '/experiment/events',
                                 self.on_event, depth=1000, latched=True)
        for arm in self.arms:
            self.create_subscription('geometry_msgs/msg/PointStamped', arm + '/hand_position',
                                     lambda m, arm=arm: self.on_hand(arm, m), depth=1000,
                                     latched=p['durable_hands'])
            self.create_subscription('diagnostic_msgs/msg/DiagnosticArray', arm + '/metrics',
                                     lambda m, arm=arm: self.on_metrics(arm, m))
        if p['csv_path']:
            directory = os.path.dirname(os.path.abspath(p['csv_path']))
            os.makedirs(directory, exist_ok=True)
            with open(p['csv_path'], 'w', newline='', encoding='utf-8') as stream:
                csv.writer(stream).writerow(CSV_FIELDS)

    def on_hand(self, arm, msg):
        try:
            rows = self.feed.hand(arm, msg)
        except BadMessage as err:
            self.logger.warning(f'dropped malformed hand_position of {arm}: {err}',
                                throttle_duration_sec=2.0, throttle_key=arm)
            return
        if rows:
            self.write(rows)

    def on_metrics(self, arm, msg):
        self.feed.metrics(arm, msg)

    def on_event(self, msg):
        try:
            rows = self.feed.event(msg)
        except BadMessage as err:
            self.logger.warning(f'dropped a {err}', throttle_duration_sec=2.0)
            return
        if rows:
            self.write(rows)

    def write(self, rows):
        if self.params['csv_path']:
            with open(self.params['csv_path'], 'a', newline='', encoding='utf-8') as stream:
                writer = csv.writer(stream)
                for row in rows:
                    writer.writerow([row[k] for k in CSV_FIELDS])
        for row in rows:
            values = {k: row[k] for k in CSV_FIELDS}
            self.pub.publish(make_diagnostics(self, 0, row['model'], values))
            evaluation = f"step {row['step']}{' (tool)' if row['tool'] else ''} {row['model']}"
            bridged = (f" ({row['bridged']} across a gap in the hand stream)"
                       if row['bridged'] else '')
            self.logger.info(f"{evaluation}: mean {1000 * (row['mean_m'] or np.nan):.1f} mm "
                             f"over {row['stops'] - row['missing']} stops{bridged}")
            for index, before, after in row['gaps']:
                self.logger.warning(f'{evaluation}: stop {index} missing: no hand sample '
                                    f'within {self.params["stop_tolerance_s"]} s of it, '
                                    f'the nearest {_ago(before)} before and {_ago(after)} '
                                    f'after (stop_max_gap_s {self.params["stop_max_gap_s"]})')

    def destroy_node(self):
        """Write the evaluations still waiting for a hand (an arm went quiet), then stop."""
        try:
            if self.started and not self._destroyed:
                rows = self.feed.flush()
                if rows:
                    self.write(rows)
        finally:
            super().destroy_node()


def _ago(seconds):
    return 'none' if seconds is None else f'{seconds:.3f} s'


def main(args=None):
    run(MetricsRecorder, args)


if __name__ == '__main__':
    main()
