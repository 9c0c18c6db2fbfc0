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
``katana-sm analyze BAG --out DIR``: the reaching metrics and figures, recomputed from a bag.

The bag (ours, or one ``ros2 bag record`` made of the same topics) must hold
``/experiment/events`` and, for each arm, ``<arm>/hand_position`` (or the topic
``--hand-topic`` names) and ``<arm>/metrics``. The arms are those the bag holds
(:func:`bag_arms`: each namespace with a controller's ``metrics``, one or many)
unless ``--arms`` names them; the one arm of a hardware graph, whose hand comes from
the camera tracker in the root namespace, is measured on ``/hand_position`` when the
bag has no ``<arm>/hand_position`` (:func:`hand_topics`). Its messages are replayed, in the
order the recorder received them, into the live recorder's own
:class:`katana_sm.core.recorder.StopRecorder`, through the same edge functions as
:mod:`katana_sm.nodes.metrics_recorder`, with the same rule (each stop measured with
the hand sample nearest its stamp, within ``--stop-tolerance``, the live recorder's
``stop_tolerance_s``), so the rows are the live recorder's rows.
Written to ``DIR``: ``metrics.csv`` (the live recorder's columns), ``summary.json``
(the form of ``katana-sm reproduce katana``, one run, the models the bag has),
``summary.md`` and figures 7a, 7b, 8a, 8b.

A bag without a needed topic, or whose topic has another message type (or another
definition of it: its type hash differs from Jazzy's), is refused with an
:class:`AnalysisError` naming it. A damaged bag is analysed as far as it can be read,
and the summary's ``warnings`` say what was left out.
"""

import argparse
import csv
import json
import os
import sys
import time

from katana_sm.core.metrics import error_stats, mean_spread, recovery_steps
from katana_sm.core.recorder import DEFAULT_MAX_GAP_S, DEFAULT_TOLERANCE_S
from katana_sm.core.strategies import STRATEGIES
from katana_sm.metrics_feed import CSV_FIELDS, MetricsFeed
from katana_sm.ros.bag_read import BagError, open_bag
from katana_sm.ros.messages import BadMessage
import numpy as np

EVENTS_TOPIC = '/experiment/events'
#: The arms of the paper's graph (``metrics_recorder``'s default ``arms``): one per strategy.
DEFAULT_ARMS = tuple(s.namespace for s in STRATEGIES)
EVENTS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
HAND_TYPE = 'geometry_msgs/msg/PointStamped'
METRICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
#: The hand the recorder measures, under each arm's namespace.
HAND_TOPIC = 'hand_position'


class AnalysisError(RuntimeError):
    """A bag cannot be analysed (missing topic, foreign type, nothing to measure)."""


def bag_arms(bag):
    """
    Return the arms a bag holds: the namespaces of its controllers' ``metrics``.

    The paper's graph's arms come in the order of the strategies' list, others after
    them by name; the recorder's own ``/metrics`` (in the root namespace) is no arm.
    """
    spaces = [topic[:-len('/metrics')] for topic, info in bag.topics.items()
              if topic.endswith('/metrics') and topic != '/metrics'
              and info.msgtype == METRICS_TYPE]
    return tuple(sorted(spaces, key=lambda arm: (
        DEFAULT_ARMS.index(arm) if arm in DEFAULT_ARMS else len(DEFAULT_ARMS), arm)))


def hand_topics(bag, arms, hand=HAND_TOPIC):
    """
    Return ``{arm: hand topic}``: ``<arm>/<hand>``, or what the bag has for one arm.

    A hardware graph has one arm (``/dsm``) whose hand is the camera tracker's, in the
    root namespace: when the bag lacks ``<arm>/<hand>`` but has ``/<hand>``, that is
    the one arm's. An absolute ``hand`` (``/hand_position``) names the topic itself.

    :raises AnalysisError: for an absolute ``hand`` with more than one arm.
    """
    arms = [arm.rstrip('/') for arm in arms]
    if hand.startswith('/'):
        if len(arms) != 1:
            raise AnalysisError(f'the hand topic {hand} is absolute: it can be the hand of '
                                f'one arm only, not of {arms}')
        return {arms[0]: hand}
    topics = {arm: f'{arm}/{hand}' for arm in arms}
    if len(arms) == 1 and topics[arms[0]] not in bag.topics and '/' + hand in bag.topics:
        topics[arms[0]] = '/' + hand
    return topics


def needed_topics(hands):
    """
    Return ``{topic: message type}`` the analysis needs.

    :param hands: ``{arm: hand topic}`` (:func:`hand_topics`).
    """
    topics = {EVENTS_TOPIC: EVENTS_TYPE}
    for arm, hand in hands.items():
        topics[hand] = HAND_TYPE
        topics[arm + '/metrics'] = METRICS_TYPE
    return topics


def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)


def check_topics(bag, hands, store=None):
    """
    Refuse a bag that lacks a needed topic or carries another type on one.

    :param hands: ``{arm: hand topic}`` (:func:`hand_topics`).
    :raises AnalysisError: naming the topic and the type (and hashes when they differ).
    """
    store = store or _typestore()
    for topic, wanted in needed_topics(hands).items():
        found = bag.topics.get(topic)
        if found is None:
            have = ', '.join(sorted(bag.topics)) or 'no topic at all'
            raise AnalysisError(f'{bag.path}: the bag has no topic {topic} ({wanted}), which '
                                f'the analysis needs; it has: {have}')
        if found.msgtype != wanted:
            carried = found.msgtype or 'an unnamed type'
            raise AnalysisError(f'{bag.path}: topic {topic} carries {carried}, not {wanted}: '
                                'refused (its messages are not of the type katana_sm reads)')
        ours = store.hash_rihs01(wanted)
        if found.type_hash and found.type_hash != ours:
            raise AnalysisError(f'{bag.path}: topic {topic} carries {found.msgtype} with type '
                                f'hash {found.type_hash}, but the Jazzy definition katana_sm uses '
                                f'has {ours}: a different {found.msgtype}, refused')


class Replay(MetricsFeed):
    """
    What :class:`katana_sm.nodes.metrics_recorder.MetricsRecorder` does with its messages.

    The same :class:`~katana_sm.metrics_feed.MetricsFeed` (the same stop recorder, the
    same model naming), fed from a bag instead of DDS; malformed messages are kept as
    warnings instead of logged.

    :param arms: arm namespaces, e.g. ``('/as', '/dsm', '/rl')``.
    :param tolerance_s: largest distance (s) between a stop and its hand sample.
    :param max_gap_s: widest gap (s) in a hand stream across which a stop is interpolated.
    """

    def __init__(self, arms=DEFAULT_ARMS, tolerance_s=DEFAULT_TOLERANCE_S,
                 max_gap_s=DEFAULT_MAX_GAP_S):
        super().__init__(arms, tolerance_s, max_gap_s)
        self.rows = []
        self.dropped = []

    def on_hand(self, arm, msg):
        try:
            self.rows.extend(self.hand(arm, msg))
        except BadMessage as err:
            self.dropped.append(f'a malformed hand_position of {arm}: {err}')

    def on_metrics(self, arm, msg):
        self.metrics(arm, msg)

    def on_event(self, msg):
        try:
            self.rows.extend(self.event(msg))
        except BadMessage as err:
            self.dropped.append(f'a {err}')


def replay(bag, hands, store=None, tolerance_s=DEFAULT_TOLERANCE_S,
           max_gap_s=DEFAULT_MAX_GAP_S):
    """
    Replay a bag's events, hands and metrics; return ``(rows, warnings)``.

    ``rows`` are the live recorder's rows (plus ``errors_m``, every stop's error).

    :param hands: ``{arm: hand topic}`` (:func:`hand_topics`).
    :param tolerance_s: largest distance (s) between a stop's stamp and its hand sample.
    :param max_gap_s: widest gap (s) in a hand stream across which a stop is interpolated.
    """
    store = store or _typestore()
    topics = needed_topics(hands)
    handlers = {}
    state = Replay(tuple(hands), tolerance_s, max_gap_s)
    handlers[EVENTS_TOPIC] = state.on_event
    for arm in state.arms:
        handlers[hands[arm]] = lambda m, arm=arm: state.on_hand(arm, m)
        handlers[arm + '/metrics'] = lambda m, arm=arm: state.on_metrics(arm, m)
    undecodable = {}
    for topic, _, data in bag.messages(topics):
        try:
            msg = store.deserialize_cdr(data, topics[topic])
        except Exception:  # a damaged payload: rosbags raises assorted errors
            undecodable[topic] = undecodable.get(topic, 0) + 1
            continue
        handlers[topic](msg)
    # As the live recorder at shutdown: what still waits for a hand that never came.
    state.rows.extend(state.flush())
    warnings = list(bag.warnings)
    for topic, count in sorted(undecodable.items()):
        warnings.append(f'{count} message(s) on {topic} could not be decoded: skipped')
    if state.dropped:
        warnings.append(f'{len(state.dropped)} malformed message(s) dropped, the first: '
                        f'{state.dropped[0]}')
    if state.open_evaluation is not None:
        step, tool = state.open_evaluation
        warnings.append(f'the evaluation at step {step}{" with the tool" if tool else ""} '
                        'has no end in the bag: left out (the recording stopped during it)')
    return state.rows, warnings


# -- the summary, in reproduce's form -------------------------------------------------------------


def _stats(errors, within_m, lost_m):
    """Return an evaluation's statistics, ``lost`` as a count of its stops (as reproduce's)."""
    if not len(errors):
        return {'mean': None, 'median': None, 'p90': None, 'within': None, 'lost': None}
    stats = error_stats(errors, within_m, lost_m)
    stats['lost'] = int(round(stats['lost'] * len(errors)))
    return stats


def run_summary(rows, within_m, recovery_factor, lost_m):
    """
    Return the headline numbers per model, as ``katana.seed_summary`` does for a seed.

    ``before_tool`` is the last evaluation without the tool, ``after_tool`` the first
    with it, ``final`` the last.
    """
    models = list(dict.fromkeys(r['model'] for r in rows))
    out = {}
    for name in models:
        evs = [r for r in rows if r['model'] == name]
        plain = [r for r in evs if not r['tool']]
        tooled = [r for r in evs if r['tool']]
        before = plain[-1] if plain else None
        after = tooled[0] if tooled else None
        final = evs[-1]
        row = {}
        for phase, ev in (('before_tool', before), ('after_tool', after), ('final', final)):
            stats = _stats(ev['errors_m'] if ev is not None else [], within_m, lost_m)
            row[f'error_{phase}_m'] = stats['mean']
            row[f'median_{phase}_m'] = stats['median']
            row[f'p90_{phase}_m'] = stats['p90']
            row[f'within_{phase}'] = stats['within']
            row[f'lost_{phase}'] = stats['lost']
        reference = row['error_before_tool_m']
        scored = [r for r in tooled if r['mean_m'] is not None]
        if scored and reference is not None:
            row['recovery_steps'] = recovery_steps(
                [r['step'] for r in scored], [r['mean_m'] for r in scored], tooled[0]['step'],
                reference, recovery_factor)
        else:
            row['recovery_steps'] = None
        row['neurons_before_tool'] = before['neurons'] if before is not None else None
        row['neurons_final'] = final['neurons']
        out[name] = row
    return out


def summarise(rows, bag, arms, within_m, recovery_factor, lost_m, warnings, wall_time_s):
    """Return ``summary.json``'s content: ``reproduce``'s keys, for the one run in the bag."""
    from katana_sm.experiments.katana_figures import SUMMARY_KEYS

    per_run = run_summary(rows, within_m, recovery_factor, lost_m)
    models = {}
    for name, values in per_run.items():
        models[name] = {key: mean_spread([values[key]]) for key in SUMMARY_KEYS}
        models[name]['recovered_seeds'] = int(values['recovery_steps'] is not None)
    tooled = [r['step'] for r in rows if r['tool']]
    return {
        'experiment': 'katana',
        'source': 'bag',
        'bag': os.path.abspath(bag.path),
        'storage': bag.storage,
        'seeds': [],  # a bag does not say which seed the graph ran
        'protocol': 'continuous',
        'measure': None,
        'models': models,
        'per_seed': {'bag': per_run},
        'wall_time_s': float(wall_time_s),
        'seed_wall_time_s': [],
        'target_scale': [],
        'babbling_blocked_steps': [],
        'config': {'arms': list(arms),
                   'eval': {'within_m': within_m, 'recovery_factor': recovery_factor,
                            'lost_m': lost_m},
                   'tool': {'at_step': tooled[0] if tooled else None}},
        'evaluations': [{k: r[k] for k in CSV_FIELDS + ('errors_m',)} for r in rows],
        'messages': {name: t.count for name, t in sorted(bag.topics.items())},
        'warnings': list(warnings),
    }


def _mm(value, digits=1):
    return 'n/a' if value is None else f'{1000 * value:.{digits}f}'


def table_markdown(rows):
    """Return the per-evaluation rows as a Markdown table (errors in mm)."""
    lines = ['| step | tool | model | stops | missing | bridged | neurons | mean (mm) | '
             'median (mm) | p90 (mm) |', '|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['step']} | {'yes' if r['tool'] else 'no'} | {r['model']} | "
                     f"{r['stops']} | {r['missing']} | {r['bridged']} | {r['neurons']} | "
                     f"{_mm(r['mean_m'], 3)} | "
                     f"{_mm(r['median_m'], 3)} | {_mm(r['p90_m'], 3)} |")
    return '\n'.join(lines)


def summary_markdown(summary, rows):
    """Return ``summary.md``: the headline table and every evaluation."""
    lines = ['# Katana node graph: metrics recomputed from a bag', '',
             f"Bag `{summary['bag']}` ({summary['storage']}); "
             f"{sum(summary['messages'].values())} messages read.", '',
             '| model | error before tool (mm) | right after tool (mm) | final (mm) | '
             'recovery (steps) | neurons before tool | neurons final |',
             '|---|---|---|---|---|---|---|']
    for name, m in summary['per_seed']['bag'].items():
        recovery = 'never' if m['recovery_steps'] is None else str(m['recovery_steps'])
        lines.append(f"| {name} | {_mm(m['error_before_tool_m'])} | "
                     f"{_mm(m['error_after_tool_m'])} | {_mm(m['error_final_m'])} | {recovery} | "
                     f"{m['neurons_before_tool']} | {m['neurons_final']} |")
    lines += ['', 'Every evaluation (per-stop errors, as the live recorder reports them):', '',
              table_markdown(rows), '']
    if summary['warnings']:
        lines += ['Warnings:', ''] + [f'- {w}' for w in summary['warnings']] + ['']
    return '\n'.join(lines)


def write_csv(rows, path):
    """Write the rows with the live recorder's columns and number formatting."""
    with open(path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(CSV_FIELDS)
        for row in rows:
            writer.writerow([row[k] for k in CSV_FIELDS])


def write_figures(rows, out_dir, tool_step):
    """Write figures 7a, 7b, 8a and 8b of the run; return their paths."""
    from katana_sm.experiments.plotting import (COLOURS, ERROR_LABEL, figure, finish,
                                                NEURONS_LABEL)

    models = list(dict.fromkeys(r['model'] for r in rows))

    def series(name, tool, key):
        picked = [r for r in rows if r['model'] == name and r['tool'] == tool and
                  r[key] is not None]
        return (np.array([r['step'] for r in picked], dtype=float),
                np.array([r[key] for r in picked], dtype=float),
                np.array([r['neurons'] for r in picked], dtype=float))

    paths = []
    fig, ax = figure(figsize=(7, 4))
    for name in models:
        steps, errors, _ = series(name, False, 'mean_m')
        ax.plot(steps, 1000 * errors, '-o', markersize=3, color=COLOURS.get(name), label=name)
    ax.set_yscale('log')
    paths.append(finish(fig, ax, os.path.join(out_dir, 'fig7a.png'),
                        '7a) reaching error during development (from a bag)', 'babbling step',
                        ERROR_LABEL))

    fig, ax = figure(figsize=(7, 4))
    if tool_step is not None:
        for name in models:
            s0, e0, _ = series(name, False, 'mean_m')
            s1, e1, _ = series(name, True, 'mean_m')
            ax.plot(np.concatenate([s0, s1]) - tool_step, 1000 * np.concatenate([e0, e1]),
                    '-o', markersize=3, color=COLOURS.get(name), label=name)
        ax.axvline(0, color='gray', linewidth=0.8)
        ax.set_yscale('log')
        labels = {'xlabel': f'babbling steps after the tool (added at step {tool_step})',
                  'ylabel': ERROR_LABEL}
    else:
        ax.text(0.5, 0.5, 'no tool in this run', ha='center', transform=ax.transAxes)
        labels = {'legend': False}
    paths.append(finish(fig, ax, os.path.join(out_dir, 'fig7b.png'),
                        '7b) reaching error when the tool is added (from a bag)', **labels))

    fig, ax = figure(figsize=(7, 4))
    for name in models:
        for tool in (False, True):
            steps, _, neurons = series(name, tool, 'mean_m')
            if len(steps):
                ax.plot(steps, neurons, '-' if not tool else '--', color=COLOURS.get(name),
                        label=None if tool else name)
    if tool_step is not None:
        ax.axvline(tool_step, color='gray', linewidth=0.8)
    paths.append(finish(fig, ax, os.path.join(out_dir, 'fig8a.png'),
                        '8a) recruited neurons (from a bag)', 'babbling step', NEURONS_LABEL))

    fig, ax = figure(figsize=(7, 4))
    for name in models:
        for tool in (False, True):
            _, errors, neurons = series(name, tool, 'mean_m')
            if len(errors):
                ax.plot(neurons, 1000 * errors, '--' if tool else '-o', markersize=3,
                        color=COLOURS.get(name),
                        label=f'{name}, with the tool' if tool else name)
    ax.set_xscale('symlog', linthresh=10)
    ax.set_yscale('log')
    paths.append(finish(fig, ax, os.path.join(out_dir, 'fig8b.png'),
                        '8b) reaching error against recruited neurons (from a bag)',
                        NEURONS_LABEL, ERROR_LABEL))
    return paths


def analyze(bag, out_dir, arms=None, within_m=None, recovery_factor=None, lost_m=None,
            figures=True, hand=HAND_TOPIC, tolerance_s=DEFAULT_TOLERANCE_S,
            max_gap_s=DEFAULT_MAX_GAP_S, view_stop=-1):
    """
    Recompute the reaching metrics of a recorded run and write them to ``out_dir``.

    :param bag: a bag directory or storage file.
    :param arms: the arm namespaces the graph ran (default: those the bag holds,
        :func:`bag_arms`).
    :param within_m: the distance that counts as reached (default: the harness's 5 mm).
    :param recovery_factor: recovery threshold (default: the harness's 1.5).
    :param lost_m: the distance beyond which a stop counts as lost (default: the
        harness's ``eval.lost_m``, 50 mm).
    :param figures: also write figures 7a, 7b, 8a, 8b and, when the bag has the
        controllers' markers, the viewer's pictures
        (:mod:`katana_sm.experiments.view_figures`: one per evaluation, and the coverage).
    :param view_stop: the stop each evaluation's picture shows (negative: from the end;
        default the last).
    :param hand: the hand topic under each arm (``true_hand_position`` for a bag of the
        vision graph, whose recorder measures the simulator's true hand), or for one arm
        an absolute topic (see :func:`hand_topics`).
    :param tolerance_s: largest distance (s) between a stop's stamp and the hand sample
        that measures it (the live recorder's ``stop_tolerance_s``).
    :param max_gap_s: widest gap (s) in a hand stream across which a stop is measured by
        interpolation (the live recorder's ``stop_max_gap_s``; 0: never).
    :return: the summary (also ``summary.json``), with ``rows`` and ``files``.
    :raises AnalysisError: for a missing topic, a foreign type, no arm or no evaluation.
    :raises BagError: for a bag that cannot be read at all.
    """
    from katana_sm.core.protocol import EvalConfig

    started = time.perf_counter()
    defaults = EvalConfig()
    within_m = defaults.within_m if within_m is None else float(within_m)
    recovery_factor = defaults.recovery_factor if recovery_factor is None \
        else float(recovery_factor)
    lost_m = defaults.lost_m if lost_m is None else float(lost_m)
    store = _typestore()
    with open_bag(bag) as opened:
        if arms is None:
            arms = bag_arms(opened)
            if not arms:
                have = ', '.join(sorted(opened.topics)) or 'no topic at all'
                raise AnalysisError(f"{opened.path}: no arm in the bag (no controller's "
                                    f'<namespace>/metrics topic, {METRICS_TYPE}); it has: '
                                    f'{have}')
        hands = hand_topics(opened, arms, hand)
        check_topics(opened, hands, store)
        rows, warnings = replay(opened, hands, store, tolerance_s, max_gap_s)
        if not rows:
            raise AnalysisError(f'{opened.path}: no complete evaluation in the bag (no start '
                                f'and end events on {EVENTS_TOPIC})'
                                + (f'; {"; ".join(warnings)}' if warnings else ''))
        summary = summarise(rows, opened, arms, within_m, recovery_factor, lost_m, warnings,
                            time.perf_counter() - started)
        summary['config']['hand_topics'] = dict(hands)
        summary['config']['stop_tolerance_s'] = float(tolerance_s)
        summary['config']['stop_max_gap_s'] = float(max_gap_s)
        os.makedirs(out_dir, exist_ok=True)
        files = []
        if figures:
            from katana_sm.experiments.view_figures import write_view_figures

            views, view_warnings = write_view_figures(opened, store, out_dir, view_stop)
            files += views
            summary['warnings'] += view_warnings
    path = os.path.join(out_dir, 'metrics.csv')
    write_csv(rows, path)
    files.append(path)
    if figures:
        files += write_figures(rows, out_dir, summary['config']['tool']['at_step'])
    path = os.path.join(out_dir, 'summary.json')
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=2)
    files.append(path)
    path = os.path.join(out_dir, 'summary.md')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(summary_markdown(summary, rows))
    files.append(path)
    summary['files'] = files
    summary['rows'] = rows
    return summary


# -- command line ---------------------------------------------------------------------------------


def _seconds(text):
    """Parse a duration >= 0 (s) for argparse."""
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not value >= 0:
        raise argparse.ArgumentTypeError(f'expected a duration >= 0 in seconds, got {text!r}')
    return value


def add_analyze_arguments(parser):
    """Add ``analyze``'s arguments to an argparse parser (for ``katana-sm analyze``)."""
    parser.add_argument('bag', help='bag directory (or .mcap / .db3 file)')
    parser.add_argument('--out', required=True, help='output directory')
    parser.add_argument('--arms', nargs='+', default=None, metavar='NS',
                        help='arm namespaces (default: those the bag holds, each with a '
                             "controller's metrics: /as /dsm /rl for the paper's graph, "
                             '/dsm for the hardware graph with model:=dsm)')
    parser.add_argument('--hand-topic', default=HAND_TOPIC, metavar='NAME',
                        help='hand topic under each arm (default hand_position, or '
                             "/hand_position for a hardware graph's one arm; "
                             'true_hand_position for the vision graph)')
    parser.add_argument('--stop-tolerance', type=_seconds, default=DEFAULT_TOLERANCE_S,
                        metavar='S', help='largest distance (s) between a stop and the hand '
                        f'sample that measures it (default {DEFAULT_TOLERANCE_S}, the live '
                        "recorder's stop_tolerance_s)")
    parser.add_argument('--stop-max-gap', type=_seconds, default=DEFAULT_MAX_GAP_S,
                        metavar='S', help='widest gap (s) in a hand stream across which a stop '
                        f'is measured by interpolation (default {DEFAULT_MAX_GAP_S}, the live '
                        "recorder's stop_max_gap_s; 0: never)")
    parser.add_argument('--no-figures', action='store_true', help='write no figures')
    parser.add_argument('--view-stop', type=int, default=-1, metavar='N',
                        help="the stop each evaluation's view picture shows (0: the first; "
                        'negative: from the end; default -1, the last)')
    return parser


def run_analyze(args):
    """Run ``analyze`` from parsed arguments; print the table; return the exit code."""
    try:
        summary = analyze(args.bag, args.out, arms=args.arms, figures=not args.no_figures,
                          hand=args.hand_topic, tolerance_s=args.stop_tolerance,
                          max_gap_s=args.stop_max_gap, view_stop=args.view_stop)
    except (AnalysisError, BagError, OSError) as err:
        print(f'katana-sm analyze: error: {err}', file=sys.stderr)
        return 2
    for warning in summary['warnings']:
        print(f'katana-sm analyze: warning: {warning}', file=sys.stderr)
    print(table_markdown(summary['rows']))
    print('all outputs in ' + os.path.abspath(args.out))
    return 0


def analyze_main(argv=None):
    """``katana-sm analyze BAG --out DIR [--arms NS ...] [--no-figures]``."""
    parser = add_analyze_arguments(argparse.ArgumentParser(
        prog='katana-sm analyze',
        description='Recompute the reaching metrics and figures from a rosbag2 bag.'))
    return run_analyze(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(analyze_main())
