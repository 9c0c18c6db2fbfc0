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
What a viewer shows of one arm: shapes in its base frame, placed at a stated offset.

Pure numpy: a node turns these :class:`Shape` lists into
``visualization_msgs/MarkerArray`` (:mod:`katana_sm.ros.markers`), and the bag
analysis reads them back. Every shape's points are in the arm's base frame
(``katana_base_link``, metres, REP 103); the arm itself stands at
:attr:`ViewConfig.offset` in one fixed frame (``world``), so that one view shows every
arm of a graph side by side (:func:`arm_offsets`).

:class:`ArmScene` keeps what a controller saw (posture, hand, target) and the
reaching task's events, and says what to draw:

- live (:meth:`ArmScene.live_shapes`): the arm as a line strip through its joint
  frames (from the kinematics), its joints, the hand it was given, the target, a
  label;
- at each finished stop (:meth:`ArmScene.stop_shapes`): the arm at that stop and
  every finished stop's error of the evaluation, a line from hand to target coloured
  by its length;
- at each evaluation's end (:meth:`ArmScene.path_shapes`): the target path of the
  continuous task and the hand's path along it;
- what the model learned (:func:`learned_shapes`), from the strategy's
  ``learned_points`` (:mod:`katana_sm.core.strategies`).

Shapes drawn at a stop, at an evaluation's end and of the learned model carry a
record (``key=value`` words, :func:`record` / :func:`parse_record`) in their text:
the model, the evaluation's step and tool, the stop, its error. A viewer ignores the
text of a shape that is not a label; the bag analysis reads it.
"""

import bisect
import dataclasses
import math
import typing

from katana_sm.core.config import check, check_range
from katana_sm.core.recorder import DEFAULT_TOLERANCE_S
import numpy as np

#: The fixed frame every marker is drawn in.
WORLD_FRAME = 'world'
#: Distance between neighbouring arms in the default layout (m): the Katana's workspace
#: with the default tool is 1.6 m across, so the arms' workspaces do not overlap.
ARM_SPACING_M = 2.0
#: Height of an arm's label above its base (m): above the highest hand with the tool.
LABEL_HEIGHT_M = 1.15
#: Stop errors at or below this are drawn green (m): the harness's "within" distance.
REACHED_M = 0.005
#: Stop errors at or beyond this are drawn red (m): a lost stop.
LOST_M = 0.05

KINDS = ('line_strip', 'line_list', 'points', 'sphere_list', 'text', 'delete')

#: matplotlib's tab10 colours (RGB), so the viewer's colours are the figures'.
TAB_COLOURS = {
    'tab:blue': (0.122, 0.467, 0.706), 'tab:orange': (1.0, 0.498, 0.055),
    'tab:green': (0.173, 0.627, 0.173), 'tab:red': (0.839, 0.153, 0.157),
    'tab:purple': (0.580, 0.404, 0.741), 'tab:brown': (0.549, 0.337, 0.294),
    'tab:pink': (0.890, 0.467, 0.761), 'tab:gray': (0.498, 0.498, 0.498),
    'tab:olive': (0.737, 0.741, 0.133), 'tab:cyan': (0.090, 0.745, 0.812)}
#: The colours of a model's layers when it has several (DSM: one per joint).
LAYER_COLOURS = ('tab:purple', 'tab:orange', 'tab:cyan', 'tab:olive', 'tab:pink',
                 'tab:brown')
HAND_RGBA = (0.0, 0.35, 1.0, 1.0)
TARGET_RGBA = (1.0, 0.45, 0.0, 1.0)
JOINT_RGBA = (0.15, 0.15, 0.17, 1.0)
LABEL_RGBA = (0.95, 0.95, 0.95, 1.0)
STOP_ARM_RGBA = (0.6, 0.6, 0.62, 0.8)


def rgba(colour, alpha=1.0):
    """Return a tab10 name (``'tab:green'``) or an RGB(A) tuple as four floats in [0, 1]."""
    if isinstance(colour, str):
        rgb = TAB_COLOURS.get(colour, TAB_COLOURS['tab:gray'])
        return tuple(float(c) for c in rgb) + (float(alpha),)
    values = tuple(float(c) for c in colour)
    return values if len(values) == 4 else values + (float(alpha),)


def arm_offsets(n_arms, spacing_m=ARM_SPACING_M):
    """
    Return where each of ``n_arms`` arms stands in the view: a row along y, centred.

    The first arm is at +y, so that seen from behind the arms (looking along +x) they
    stand left to right in report order.

    :return: ``(n_arms, 3)`` offsets (m) in the ``world`` frame.
    """
    check('n_arms', int(n_arms) >= 1, f'needs at least one arm, got {n_arms!r}')
    check_range('spacing_m', spacing_m, 0.0, 100.0)
    index = np.arange(int(n_arms), dtype=float)
    offsets = np.zeros((int(n_arms), 3))
    offsets[:, 1] = ((n_arms - 1) / 2.0 - index) * spacing_m
    return offsets


@dataclasses.dataclass(frozen=True)
class ViewConfig:
    """
    What a controller shows a viewer; the controller nodes declare these as ``view.*``.

    :param enabled: publish the markers at all.
    :param offset: where the arm stands in the view's fixed frame (m): the pose of its
        markers. The node graphs set it per arm (:func:`arm_offsets`).
    :param frame_id: the fixed frame the markers are in.
    :param rate_hz: how often the live markers (arm, hand, target) are sent, at most,
        on the wall clock (0: only at stops).
    :param learned_period_s: how often what the model learned is sent when it changed,
        on the wall clock (0: only at each evaluation, where it is always sent).
    :param max_points: the most learned points sent per arm, over all layers; a model
        with more is shown by an even subsample (each layer keeps its share). The
        cloud is built on the controller's executor: 5000 points take about 25 ms to
        build and serialise, 20000 about 170 ms (docs/viewing.md).
    """

    enabled: bool = True
    offset: typing.Tuple[float, ...] = (0.0, 0.0, 0.0)
    frame_id: str = WORLD_FRAME
    rate_hz: float = 10.0
    learned_period_s: float = 1.0
    max_points: int = 5000

    def __post_init__(self):
        check('offset', len(self.offset) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in self.offset), f'needs three finite numbers (m), got {list(self.offset)}')
        check('frame_id', isinstance(self.frame_id, str) and self.frame_id.strip() != ''
              and not self.frame_id.startswith('/'),
              f"needs a frame name (no leading '/'), got {self.frame_id!r}")
        check_range('rate_hz', self.rate_hz, 0.0, 1000.0)
        check_range('learned_period_s', self.learned_period_s, 0.0, 3600.0)
        check_range('max_points', self.max_points, 0, 10_000_000)


@dataclasses.dataclass(frozen=True)
class Shape:
    """
    One thing to draw, in the arm's base frame.

    :param ns: its name (a marker namespace): ``arm``, ``hand``, ``stops`` ...
    :param kind: one of :data:`KINDS`; ``delete`` takes the shape ``ns`` away.
    :param points: ``(k, 3)`` (m); a text's one point is where it stands.
    :param colour: RGBA, four floats in [0, 1].
    :param scale: line width, point or sphere diameter, or text height (m).
    :param colours: ``(k, 4)`` RGBA per point, or None (all ``colour``).
    :param text: a label's text, or a record (:func:`record`) on another kind.
    """

    ns: str
    kind: str
    points: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    colour: typing.Tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)
    scale: float = 0.01
    colours: typing.Optional[np.ndarray] = None
    text: str = ''

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f'shape {self.ns!r}: kind {self.kind!r} is not one of {KINDS}')
        points = np.asarray(self.points, dtype=float).reshape(-1, 3)
        object.__setattr__(self, 'points', points)
        if self.colours is not None:
            colours = np.asarray(self.colours, dtype=float).reshape(-1, 4)
            if len(colours) != len(points):
                raise ValueError(f'shape {self.ns!r}: {len(colours)} colours for '
                                 f'{len(points)} points')
            object.__setattr__(self, 'colours', colours)


def record(**values):
    """
    Return ``values`` as ``key=value`` words (a shape's record).

    :raises ValueError: for a key or value with a space or an ``=`` in it.
    """
    words = []
    for key, value in values.items():
        if isinstance(value, bool):
            value = int(value)
        elif isinstance(value, float):
            value = repr(value)
        text = str(value)
        if not key or any(c in key + text for c in ' =\n'):
            raise ValueError(f'record {key}={text!r}: no spaces, newlines or "=" allowed')
        words.append(f'{key}={text}')
    return ' '.join(words)


def parse_record(text):
    """Return ``{key: text}`` of a record (:func:`record`); words without ``=`` are skipped."""
    out = {}
    for word in str(text).split():
        key, sep, value = word.partition('=')
        if sep:
            out[key] = value
    return out


def arm_points(arm, theta):
    """
    Return the arm's polyline: the base, the shoulder, the elbow, the wrist, the TCP.

    :param arm: a :class:`~katana_sm.core.katana.KatanaArm` (its tool included).
    :param theta: ``(4,)`` joint positions (rad).
    :return: ``(5, 3)`` (m) in the base frame.
    """
    frames = arm.joint_frames(np.asarray(theta, dtype=float))
    return np.vstack([np.zeros((1, 3)), frames])


def error_colour(error_m):
    """Return the RGBA of a stop's error: green when reached, through yellow, red when lost."""
    if error_m is None or not math.isfinite(error_m):
        return (0.5, 0.5, 0.5, 1.0)
    t = min(1.0, max(0.0, (error_m - REACHED_M) / (LOST_M - REACHED_M)))
    # Green (0.1, 0.75, 0.2) to yellow (1, 0.85, 0) to red (0.9, 0.1, 0.1).
    if t < 0.5:
        u = 2.0 * t
        return (0.1 + 0.9 * u, 0.75 + 0.1 * u, 0.2 - 0.2 * u, 1.0)
    u = 2.0 * t - 1.0
    return (1.0 - 0.1 * u, 0.85 - 0.75 * u, 0.1 * u, 1.0)


def subsample(points, keep):
    """Return ``keep`` of ``points``' rows, evenly spread and in order (all if fewer)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if keep >= len(points):
        return points
    if keep <= 0:
        return points[:0]
    return points[np.linspace(0, len(points) - 1, int(keep)).round().astype(int)]


def learned_shapes(layers, colour, max_points, **values):
    """
    Return the shapes of what a model learned: one point cloud per layer.

    :param layers: ``[(label, (k, 3) points in m)]``, a strategy's ``learned_points``.
    :param colour: the strategy's colour, for a model of one layer; several layers take
        :data:`LAYER_COLOURS` in turn.
    :param max_points: the most points over all layers; each layer keeps its share.
    :param values: the record every cloud carries (model, step, tool, ...); ``layer``,
        ``neurons`` and ``shown`` are added per layer.
    """
    total = sum(len(points) for _, points in layers)
    shapes = []
    for i, (label, points) in enumerate(layers):
        share = len(points) if total <= max_points else int(max_points * len(points) / total)
        kept = subsample(points, share)
        layer_colour = rgba(colour) if len(layers) == 1 else \
            rgba(LAYER_COLOURS[i % len(LAYER_COLOURS)])
        shapes.append(Shape(f'learned/{label}', 'points', kept, layer_colour, 0.012,
                            text=record(**values, layer=label, neurons=len(points),
                                        shown=len(kept))))
    return shapes


@dataclasses.dataclass(frozen=True)
class StopView:
    """
    One finished stop as the arm's controller saw it.

    :param index: the stop's index in its evaluation.
    :param stamp_ns: the stop's stamp (the reaching task's).
    :param sample_ns: the stamp of the sample that shows it: the first at or after the
        stop's (in lock-step, the same).
    :param target: ``(3,)`` the stop's target (m).
    :param hand: ``(3,)`` the hand the controller was given then (m).
    :param theta: ``(4,)`` the posture then (rad).
    :param error_m: the hand-target distance (m).
    """

    index: int
    stamp_ns: int
    sample_ns: int
    target: np.ndarray
    hand: np.ndarray
    theta: np.ndarray
    error_m: float


class ArmScene:
    """
    The viewer's account of one arm: what its controller saw, and the task's events.

    :param arm: the arm's :class:`~katana_sm.core.katana.KatanaArm`, without a tool.
    :param tool_length: the tool it takes (m).
    :param name: the model's name (the label, the records).
    :param colour: the strategy's colour.
    """

    def __init__(self, arm, tool_length, name, colour):
        self._arms = {False: arm, True: arm.with_tool(tool_length)}
        self.name = str(name)
        self.colour = rgba(colour)
        self.tool = False
        self.phase = None
        #: ``(theta, hand, target, stamp_ns)`` of the last sample, or None.
        self.latest = None
        #: ``{'step', 'tool', 'stops'}`` of the evaluation under way, or None.
        self.evaluation = None
        self.stops = []
        self.unresolved = 0
        self._stamps = []
        self._samples = []
        self._pending = []

    @property
    def arm(self):
        """The arm as it is now (with the tool once it has it)."""
        return self._arms[self.tool]

    def set_phase(self, phase):
        """Follow ``/experiment/phase``; the first ``tool`` gives the arm its tool."""
        self.phase = phase
        if phase == 'tool':
            self.tool = True

    def sample(self, theta, hand, stamp_ns, target=None):
        """
        Take one consistent state (a control cycle's); return the stops it resolves.

        :param theta: ``(4,)`` (rad). :param hand: ``(3,)`` (m).
        :param stamp_ns: the state's stamp. :param target: ``(3,)`` or None.
        :return: the :class:`StopView` list newly finished, in stop order.
        """
        theta = np.array(theta, dtype=float)
        hand = np.array(hand, dtype=float)
        target = None if target is None else np.array(target, dtype=float)
        self.latest = (theta, hand, target, int(stamp_ns))
        if self.evaluation is None:
            return []
        if self._stamps and stamp_ns < self._stamps[-1]:
            return []  # an older state (a reordered message): the paths stay in time order
        self._stamps.append(int(stamp_ns))
        self._samples.append((theta, hand, target))
        return self._resolve()

    def start(self, step, tool, n_stops):
        """Begin an evaluation (the ``start`` event): its stops and paths start empty."""
        self.evaluation = {'step': int(step), 'tool': bool(tool), 'stops': int(n_stops)}
        self.stops = []
        self.unresolved = 0
        self._stamps, self._samples, self._pending = [], [], []

    def stop(self, index, stamp_ns, target):
        """Take the ``stop`` event (a stop ended); return the stops now finished, maybe none."""
        if self.evaluation is None:
            return []
        self._pending.append((int(index), int(stamp_ns), np.array(target, dtype=float)))
        return self._resolve()

    def _resolve(self, sample_for=None):
        """
        Finish the waiting stops a sample measures; return them, in stop order.

        :param sample_for: ``stamp -> index`` of the sample measuring a stop, or None if
            none does yet (default: the first sample at or after the stop's stamp).
        """
        if sample_for is None:
            def sample_for(stamp):
                at = bisect.bisect_left(self._stamps, stamp)
                return at if at < len(self._stamps) else None
        done = []
        waiting = []
        for index, stamp, target in self._pending:
            at = sample_for(stamp)
            if at is None:
                waiting.append((index, stamp, target))
                continue
            theta, hand, _ = self._samples[at]
            view = StopView(index, stamp, self._stamps[at], target, hand, theta,
                            float(np.linalg.norm(hand - target)))
            self.stops.append(view)
            done.append(view)
        self._pending = waiting
        return done

    def settle(self, tolerance_s=DEFAULT_TOLERANCE_S):
        """
        Resolve the stops still waiting with the last sample, if it is within ``tolerance_s``.

        The task's ``end`` event follows its last ``stop`` at once, often before a sample
        at or after that stop's stamp: the last sample before it then measures the stop, as
        the metrics recorder measures it (the nearest sample within its tolerance).
        :return: the :class:`StopView` list so finished, in stop order.
        """
        if self.evaluation is None or not self._stamps:
            return []
        last = len(self._stamps) - 1
        tolerance_ns = int(round(float(tolerance_s) * 1e9))
        return self._resolve(
            lambda stamp: last if abs(stamp - self._stamps[last]) <= tolerance_ns else None)

    def end(self):
        """
        End the evaluation (the ``end`` event): return its paths' shapes, or ``[]``.

        Stops no sample came for are counted in :attr:`unresolved` (call :meth:`settle`
        first to measure those the last sample is near enough).
        """
        if self.evaluation is None:
            return []
        shapes = self.path_shapes()
        self.unresolved = len(self._pending)
        self._pending = []
        self.evaluation = None
        return shapes

    def _record(self, **extra):
        values = {'model': self.name}
        if self.evaluation is not None:
            values.update(step=self.evaluation['step'], tool=self.evaluation['tool'],
                          stops=self.evaluation['stops'])
        values.update(extra)
        return record(**values)

    def status(self):
        """Return the label's second line: what the arm is doing."""
        if self.evaluation is not None:
            ev = self.evaluation
            text = f"evaluation at step {ev['step']}{' (tool)' if ev['tool'] else ''}"
            if self.stops:
                last = self.stops[-1]
                text += (f', stop {last.index + 1} of {ev["stops"]}: '
                         f'{1000.0 * last.error_m:.1f} mm')
            return text
        if self.phase is None:
            return 'waiting'
        return 'babbling' + (' with the tool' if self.tool else '')

    def label_shape(self):
        """Return the label: the model's name and what it does, above the arm."""
        return Shape('label', 'text', [(0.0, 0.0, LABEL_HEIGHT_M)], LABEL_RGBA, 0.08,
                     text=f'{self.name}\n{self.status()}')

    def live_shapes(self):
        """Return the live shapes: the arm, its joints, the hand, the target, the label."""
        shapes = [self.label_shape()]
        if self.latest is None:
            return shapes
        theta, hand, target, _ = self.latest
        points = arm_points(self.arm, theta)
        shapes += [Shape('arm', 'line_strip', points, self.colour, 0.02),
                   Shape('joints', 'sphere_list', points[1:4], JOINT_RGBA, 0.04),
                   Shape('hand', 'sphere_list', [hand], HAND_RGBA, 0.04)]
        if target is not None and self.evaluation is not None:
            shapes.append(Shape('target', 'sphere_list', [target], TARGET_RGBA, 0.04))
        else:
            shapes.append(Shape('target', 'delete'))
        return shapes

    def stop_shapes(self, stop):
        """
        Return the shapes of a finished stop: the arm then, and every stop's error so far.

        The arm at the stop (``stop_arm``) carries the stop's record: ``model``, ``step``,
        ``tool``, ``stops``, ``stop`` (its index), ``error_m``, ``stamp_ns``.
        """
        lines = np.empty((2 * len(self.stops), 3))
        colours = np.empty((2 * len(self.stops), 4))
        for i, s in enumerate(self.stops):
            lines[2 * i], lines[2 * i + 1] = s.hand, s.target
            colours[2 * i] = colours[2 * i + 1] = error_colour(s.error_m)
        record_text = self._record(stop=stop.index, error_m=stop.error_m,
                                   stamp_ns=stop.sample_ns)
        return [
            Shape('stop_arm', 'line_strip', arm_points(self.arm, stop.theta), STOP_ARM_RGBA,
                  0.012, text=record_text),
            Shape('stops', 'line_list', lines, (1.0, 1.0, 1.0, 1.0), 0.006, colours,
                  text=self._record(finished=len(self.stops))),
            Shape('stop_targets', 'sphere_list', lines[1::2], TARGET_RGBA, 0.02,
                  colours[1::2]),
            Shape('stop_hands', 'sphere_list', lines[0::2], HAND_RGBA, 0.02)]

    def clear_shapes(self):
        """Return the shapes that take the last evaluation's stops and paths away."""
        return [Shape(ns, 'delete') for ns in ('stop_arm', 'stops', 'stop_targets',
                                               'stop_hands', 'target_path', 'hand_path')]

    def path_shapes(self):
        """Return the evaluation's target path and the hand's path along it, so far."""
        targets = np.array([t for _, _, t in self._samples if t is not None]).reshape(-1, 3)
        hands = np.array([h for _, h, _ in self._samples]).reshape(-1, 3)
        return [Shape('target_path', 'line_strip', targets, TARGET_RGBA, 0.004,
                      text=self._record(samples=len(targets))),
                Shape('hand_path', 'line_strip', hands, self.colour, 0.004,
                      text=self._record(samples=len(hands)))]
