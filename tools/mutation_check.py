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
Mutation check: whether a test catches each hand-written mutation of the code under test.

Each mutation of :data:`MUTATIONS` replaces one snippet of one file (a sign flipped,
a clamp dropped, an off-by-one, a write skipped) in a copy of the repository, runs
the tests that concern that file there (``pytest -x``), and reports it ``caught`` (a
test failed, or the run hung past ``--timeout-s``) or ``survived``. The unmutated
copy must pass those tests first. The working tree is never modified. Not part of
``make test``: it runs each test file once per mutation.

Run it from the repository root, in a loopback-only network namespace (the recorder's
tests start DDS participants)::

    unshare -n sh -c 'ip link set lo up && .venv/bin/python tools/mutation_check.py'
    .venv/bin/python tools/mutation_check.py --list
    .venv/bin/python tools/mutation_check.py --only C1 C9 --timeout-s 300

Hand-written rather than generated (``mutmut``): each mutation stands for a fault the
safety or learning rule must not have, and the whole list runs in minutes on two cores.
"""

import argparse
import dataclasses
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: The tests of the models, one file each since test/ mirrors the package (they were one
#: file, test_models.py, when the mutations below were first counted): each model's
#: mutations run all of them, first its own.
_MODELS = ['test/core/test_absolute.py', 'test/core/test_dsm.py',
           'test/core/test_reinforcement.py', 'test/core/test_nearest_inverse.py',
           'test/core/test_models.py']


def _first(own, tests):
    return [own] + [test for test in tests if test != own]


#: The tests that concern each file under mutation.
TESTS = {
    'katana_sm/core/absolute.py': _first('test/core/test_absolute.py', _MODELS)
    + ['test/core/test_reaching.py'],
    'katana_sm/core/dsm.py': _first('test/core/test_dsm.py', _MODELS)
    + ['test/core/test_reaching.py', 'test/core/test_checkpoint.py'],
    'katana_sm/core/reinforcement.py': _first('test/core/test_reinforcement.py', _MODELS)
    + ['test/core/test_reaching.py', 'test/core/test_checkpoint.py'],
    'katana_sm/core/selection.py': ['test/core/test_selection.py'] + _MODELS,
    'katana_sm/core/controller.py': ['test/core/test_controller.py',
                                     'test/core/test_workspace.py',
                                     'test/core/test_joints.py'],
    'katana_sm/core/workspace.py': ['test/core/test_workspace.py'],
    'katana_sm/core/joints.py': ['test/core/test_joints.py', 'test/core/test_controller.py'],
    'katana_sm/core/recorder.py': ['test/core/test_recorder.py'],
    'katana_sm/ros/bag.py': ['test/ros/test_bag.py'],
}


@dataclasses.dataclass(frozen=True)
class Mutation:
    """
    One mutation: ``old`` (which must occur exactly once in ``path``) becomes ``new``.

    :param key: a short name (``C1``).
    :param path: the file, relative to the repository root.
    :param what: the fault it stands for.
    :param equivalent: why no test can catch it (the code it changes has no effect), if so.
    """

    key: str
    path: str
    old: str
    new: str
    what: str
    equivalent: str = ''


_AS, _DSM, _RL = ('katana_sm/core/absolute.py', 'katana_sm/core/dsm.py',
                  'katana_sm/core/reinforcement.py')
_SEL, _CTL, _WS = ('katana_sm/core/selection.py', 'katana_sm/core/controller.py',
                   'katana_sm/core/workspace.py')
_JS, _REC, _BAG = ('katana_sm/core/joints.py', 'katana_sm/core/recorder.py',
                   'katana_sm/ros/bag.py')

MUTATIONS = [
    # -- AS -------------------------------------------------------------------------------
    Mutation('A1', _AS, 'activity < self.config.vigilance', 'activity > self.config.vigilance',
             'recruit when the winner is near, not far'),
    Mutation('A2', _AS, 'w[k] += self.config.lms_rate', 'w[k] -= self.config.lms_rate',
             'eq. 14 LMS step away from the posture'),
    Mutation('A3', _AS, "if self.config.update == 'every_step':", 'if False:',
             'update=every_step never updates'),
    Mutation('A4', _AS, 'np.sign(diff), 0.0)', '-np.sign(diff), 0.0)',
             'act moves away from the goal posture'),
    Mutation('A5', _AS, 'np.abs(diff) > self.config.deadband * step',
             'np.abs(diff) > 0.0', 'deadband ignored'),
    Mutation('A6', _AS, 'np.minimum(1.0, np.abs(diff) / step)',
             'np.maximum(1.0, np.abs(diff) / step)', 'adaptive magnitude above a step'),
    Mutation('A7', _AS, 'if assoc.shape != (len(saw), self.space.n_joints):', 'if False:',
             'checkpoint shape of assoc unchecked'),
    # -- DSM ------------------------------------------------------------------------------
    Mutation('D1', _DSM, '> self.config.vigilance:  # eq. 20', '< self.config.vigilance:',
             'eq. 20 recruits on a small error'),
    Mutation('D2', _DSM, 'new += np.outer(gains, residual) / np.dot(gains, gains)',
             'new += np.outer(gains, residual)', 'recruitment step not normalised'),
    Mutation('D3', _DSM, 'self._laws[i].array[ks[i]] += rate * error * p_command[i]',
             'self._laws[i].array[ks[i]] -= rate * error * p_command[i]', 'LMS sign flipped'),
    Mutation('D4', _DSM,
             "start = self._x_pred if self.config.prediction == 'open_loop' else p_x",
             'start = p_x', 'open-loop prediction never integrated'),
    Mutation('D5', _DSM, 'x_dot = x_n - p_x', 'x_dot = p_x - x_n', 'observed variation reversed'),
    Mutation('D6', _DSM, 'rate = max(self.config.lms_rate, 1.0 / counts[ks[i], 0])',
             'rate = self.config.lms_rate', 'lms_schedule=count ignored'),
    Mutation('D7', _DSM, '1.0 / counts[ks[i], 0])', '1.0 / (counts[ks[i], 0] + 1.0))',
             'count schedule off by one'),
    Mutation('D8', _DSM, '(laws.T @ np.asarray(theta_dot, dtype=float)) * self.space.sensor_scale',
             '(laws.T @ np.asarray(theta_dot, dtype=float))', 'eq. 16 prediction not scaled'),
    Mutation('D9', _DSM, '.T / self.space.step', '.T * self.space.step',
             'Jacobian per step, not per rad'),
    Mutation('D10', _DSM, 'if n == size:\n            return k', 'if True:\n            return k',
             'cached winner kept after a recruitment'),
    Mutation('D11', _DSM, 'dist[-1] < bound - moved - 1e-12', 'dist[-1] < bound + moved',
             'neighbour list reused beyond its bound'),
    Mutation('D12', _DSM, 'np.exp(-(d / width) ** 2)', 'np.exp(-(d / width))',
             'local-linear kernel not gaussian'),
    Mutation('D13', _DSM, '/ max(float(h @ h), 1e-12)', '',
             'learn_interpolated step not normalised'),
    Mutation('D14', _DSM, '            self._lists[i] = None\n', '',
             'neighbour lists survive a checkpoint load',
             equivalent='_load_state only runs on a model just built, whose lists are None'),
    Mutation('D15', _DSM, 'if self._support is None or self._support[0] != sizes:',
             'if self._support is None:', 'support tree not rebuilt as layers grow'),
    Mutation('D16', _DSM, 'not self.config.respect_limits and ', '',
             'respect_limits skipped on the fast path'),
    Mutation('D17', _DSM, 'if counts.shape != (len(protos),):', 'if False:',
             'checkpoint counts shape unchecked'),
    # -- RL -------------------------------------------------------------------------------
    Mutation('R1', _RL, 'progress = self._prev_distance - distance',
             'progress = distance - self._prev_distance', 'eq. 9 progress reversed'),
    Mutation('R2', _RL, 'progress - self._prev_progress', 'progress + self._prev_progress',
             'eq. 8 delta reward summed'),
    Mutation('R3', _RL, 'self.weights + self.config.learning_rate',
             'self.weights - self.config.learning_rate', 'eq. 7 weight step reversed'),
    Mutation('R4', _RL, 'np.where(u < -tau, -1.0, 0.0)', 'np.where(u < tau, -1.0, 0.0)',
             'eq. 5 threshold: no dead zone'),
    Mutation('R5', _RL, 'adapts within a trial only."""\n        self.reset()',
             'adapts within a trial only."""', 'a new trial keeps the last weights'),
    Mutation('R6', _RL, 'self.rng.uniform(-self.config.noise,', 'self.rng.uniform(0.0,',
             'exploration noise one-sided'),
    Mutation('R7', _RL, "self.rng.bit_generator.state = json.loads(str(state['rng']))", 'pass',
             'checkpoint does not restore the generator'),
    Mutation('R8', _RL, 'self._prev_command = command\n', '',
             'the reward credits no command'),
    # -- action selection ------------------------------------------------------------------
    Mutation('S1', _SEL, 'return np.clip(fraction, 0.0, 1.0)', 'return fraction',
             'adaptive fraction unbounded'),
    Mutation('S2', _SEL, 'tol = 0.5 * step_n', 'tol = 0.0 * step_n', 'limit tolerance dropped'),
    Mutation('S3', _SEL, 'at_low = theta_n <= tol', 'at_low = theta_n < -tol',
             'lower limit never seen'),
    Mutation('S4', _SEL, '(d <= radius) | (d < now[:, None, None] - 1e-12) | (signs == 0.0)',
             '(d <= radius) | (signs == 0.0)', 'jointwise: no way back into the support'),
    Mutation('S5', _SEL, '| ~combos.any(axis=1)', '| combos.any(axis=1)',
             'exhaustive: keeping still refused outside the support'),
    Mutation('S6', _SEL, 'first(candidates) & second(candidates)',
             'first(candidates) | second(candidates)', 'two checks: either suffices'),
    Mutation('S7', _SEL, 'if gain > best:', 'if gain >= best:',
             'fast path moves for no gain'),
    Mutation('S8', _SEL, 'best = np.argmax(gain, axis=2)', 'best = np.argmin(gain, axis=2)',
             'jointwise picks the worst'),
    Mutation('S9', _SEL, 'allowed(combos[None]).all(axis=2)', 'allowed(combos[None]).any(axis=2)',
             'exhaustive: one allowed joint allows the combination'),
    Mutation('S10', _SEL, "np.argsort(np.count_nonzero(combos, axis=1), kind='stable')",
             'np.arange(len(combos))', 'ties do not prefer fewer moving joints'),
    Mutation('S11', _SEL, 'return -np.sqrt(np.add.reduce(d * d, axis=-1))',
             'return np.sqrt(np.add.reduce(d * d, axis=-1))', 'default reward sign'),
    Mutation('S12', _SEL,
             'command = command * np.take_along_axis(frac, best[..., None], axis=2)[..., 0]',
             'command = command', 'jointwise adaptive magnitude dropped'),
    # -- controller safety ------------------------------------------------------------------
    Mutation('C1', _CTL, 'v = np.clip(np.asarray(velocity, dtype=float), -self.speed_limits, '
             'self.speed_limits)', 'v = np.asarray(velocity, dtype=float)', 'no speed clamp'),
    Mutation('C2', _CTL, 'v = np.clip(v, -np.maximum(room_down, 0.0) / horizon, '
             'np.maximum(room_up, 0.0) / horizon)', 'pass', 'velocity not held at a limit'),
    Mutation('C3', _CTL, 'ahead = max(0.0, float(state_age_s)) + dt', 'ahead = dt',
             'real time: the state age ignored'),
    Mutation('C4', _CTL, 'horizon = 2.0 * dt', 'horizon = dt',
             'real time: a held command not allowed for'),
    Mutation('C5', _CTL, 'room_up = self.high - theta - np.maximum(recent.max(axis=0), 0.0) '
             '* ahead', 'room_up = self.high - theta', 'real time: running on ignored (up)'),
    Mutation('C6', _CTL, 'return np.clip(goal, self.low, self.high)', 'return goal',
             'position not clamped to the joint limits'),
    Mutation('C7', _CTL, 'goal = np.clip(np.asarray(goal, dtype=float), theta - reach, '
             'theta + reach)', 'goal = np.asarray(goal, dtype=float)',
             'position beyond a speed limit reach'),
    Mutation('C8', _CTL, 'self._recent[-1] = velocity', 'pass',
             'the velocity actually sent not remembered'),
    Mutation('C9', _CTL, 'return self._moving and float(now_s) - self._sent_s > '
             'self.config.timeout_s', 'return False', 'never stops on stale inputs'),
    Mutation('C10', _CTL, '- self._sent_s > self.config.timeout_s',
             '- self._sent_s > 10 * self.config.timeout_s', 'stale stop ten times late'),
    Mutation('C11', _CTL, 'self._moving = not stop', 'self._moving = True',
             'a stop sent still counts as moving'),
    Mutation('C12', _CTL, 'np.all(beyond <= tolerance)', 'np.all(beyond <= tolerance + 1.0)',
             'posture tolerance widened by 1 rad'),
    Mutation('C13', _CTL, 'if self.refusal:\n            raise PostureError(self.refusal)',
             'if False:\n            raise PostureError(self.refusal)',
             'a refusal forgotten once the posture looks fine'),
    Mutation('C14', _CTL, 'command = np.clip(np.asarray(babble, dtype=float), -1.0, 1.0)',
             'command = np.asarray(babble, dtype=float)', 'babbling commands not clipped'),
    Mutation('C15', _CTL, 'allowed = self.workspace.allowed_joints(theta, goal - theta) | '
             '~moving', 'allowed = np.ones(theta.shape, dtype=bool)', 'workspace ignored'),
    Mutation('C16', _CTL, 'lead = max(0.0, float(state_age_s)) + 3.0 * self.config.period_s',
             'lead = self.config.period_s', 'workspace: real-time lead ignored'),
    Mutation('C17', _CTL, 'velocity = np.where(allowed, velocity, 0.0)', 'velocity = velocity',
             'workspace hold not applied to velocity'),
    Mutation('C18', _CTL,
             'self._held_posture(theta))\n        return self.joints.positions(goal)\n',
             'goal)\n        return self.joints.positions(goal)\n',
             'workspace hold not applied to position'),
    Mutation('C19', _CTL, 'if speed <= limits[slow]:', 'if True:',
             'a step faster than a speed limit accepted'),
    Mutation('C20', _CTL, 'return self.joints.velocities(self.guard.stop_velocity())',
             'return self.joints.velocities(self.guard.held)', 'stop holds the last velocity'),
    Mutation('C21', _CTL, 'self.input_timeout_s >= 2.0 / self.rate_hz', 'True',
             'an input timeout under two periods accepted'),
    # -- workspace ----------------------------------------------------------------------
    Mutation('W1', _WS, 'frames[..., 1:, 2]', 'frames[..., 2:, 2]',
             'a joint frame skipped in the floor check'),
    Mutation('W2', _WS, 'np.maximum(self.low - hand, 0.0)', 'np.zeros_like(hand)',
             'lower hand bounds ignored'),
    Mutation('W3', _WS, 'np.all(after <= now + TOLERANCE_M, axis=-1)',
             'np.any(after <= now + TOLERANCE_M, axis=-1)', 'one kept constraint suffices'),
    Mutation('W4', _WS, 'for size in range(len(moving) - 1, 0, -1)',
             'for size in range(1, len(moving))', 'smallest subsets of joints first'),
    Mutation('W5', _WS, 'allowed = masks[int(np.argmax(ok))]',
             'allowed = masks[int(np.argmin(ok))]', 'an inadmissible subset kept'),
    Mutation('W6', _WS, 'config.table_z_m + config.table_margin_m', 'config.table_z_m',
             'table margin dropped'),
    # -- joint sets -------------------------------------------------------------------
    Mutation('J1', _JS, 'missing = [j for j in self.controller_joints if j not in names]',
             'missing = []', 'a missing joint not noticed'),
    Mutation('J2', _JS, "if repeated:\n            raise JointStateError(f'joint_states names",
             "if False:\n            raise JointStateError(f'joint_states names",
             'a repeated joint name accepted'),
    Mutation('J3', _JS, 'if not np.all(np.isfinite(used)):', 'if False:',
             'a non-finite model joint accepted'),
    Mutation('J4', _JS, 'if self._held is not None:\n            return False',
             'if False:\n            return False', 'the unused joints latched again'),
    Mutation('J5', _JS, 'out = np.zeros(self.n_joints)', 'out = np.ones(self.n_joints)',
             'unused joints sent 1 rad/s'),
    Mutation('J6', _JS, 'out[self.unused_index] = self._held', 'out[self.unused_index] = 0.0',
             'unused joints sent to 0 rad'),
    Mutation('J7', _JS, 'if len(names) != positions.size:', 'if False:',
             'names and positions of different lengths accepted'),
    # -- stop recorder ---------------------------------------------------------------------
    Mutation('M1', _REC, 'abs(t - stamp_ns) <= self.tolerance_ns]',
             'abs(t - stamp_ns) < self.tolerance_ns]', 'tolerance boundary excluded'),
    Mutation('M2', _REC, 'key=lambda t: (abs(t - stamp_ns), t)',
             'key=lambda t: (abs(t - stamp_ns), -t)', 'of two as near, the later'),
    Mutation('M3', _REC, 'after - before > self.max_gap_ns', 'after - before >= self.max_gap_ns',
             'gap boundary excluded'),
    Mutation('M4', _REC, '(1.0 - w) * self._hands[arm][before] + w * self._hands[arm][after]',
             'w * self._hands[arm][before] + (1.0 - w) * self._hands[arm][after]',
             'interpolation weights swapped'),
    Mutation('M5', _REC, 'if len(stamps) > self.history:', 'if False:', 'history unbounded'),
    Mutation('M6', _REC, 'int(SETTLE_S * 1e9)', 'int(SETTLE_S * 1e12)',
             'a quiet arm waited for 1000 s'),
    Mutation('M7', _REC, "'missing': ev['stops'] - len(errors)", "'missing': 0",
             'missing stops not counted'),
    Mutation('M8', _REC, 'while self._ended and id(self._ended[0]) not in pending:',
             'while self._ended:', 'rows out before their stops are settled'),
    Mutation('M9', _REC, "ev['bridged'][arm] += bridged", 'pass', 'bridged stops not counted'),
    Mutation('M10', _REC, "self._newest > ev['last_stop_ns'] + self.tolerance_ns",
             'self._newest > stamp + self.tolerance_ns',
             "a late arm's stop given up before its evaluation's last"),
    # -- bag recorder ----------------------------------------------------------------------
    Mutation('B1', _BAG, 'batch.sort(key=lambda item: item[:2])', 'pass',
             "a wake-up's messages not in stamp order"),
    Mutation('B2', _BAG, 'stamp = max(int(received) or time.time_ns(), self._last_stamp + 1)',
             'stamp = int(received) or time.time_ns()', 'stamps not strictly increasing'),
    Mutation('B3', _BAG, '            topic.count += 1\n', '', 'per-topic counts not kept'),
    Mutation('B4', _BAG, 'self._writer.write(topic.connection, stamp, bytes(data))', 'pass',
             'messages not written'),
    Mutation('B5', _BAG, '                pass\n            self._write_pending()\n',
             '                pass\n', 'what arrived before close not written'),
    Mutation('B6', _BAG, 'reliable = all(q.reliability != ReliabilityPolicy.BEST_EFFORT '
             'for q in offers)', 'reliable = True', 'best-effort publishers not matched'),
    Mutation('B7', _BAG, 'durable = bool(offers) and all(', 'durable = False and all(',
             'latched (transient-local) messages missed'),
    Mutation('B8', _BAG, 'return not topic_or_service_is_hidden(name)', 'return True',
             'hidden topics recorded'),
    Mutation('B9', _BAG, 'digest = sorted(announced)[0] if announced else ours',
             'digest = ours', "the publisher's type hash not recorded"),
    Mutation('B10', _BAG, "full = text if text.startswith('/') else '/' + text", 'full = text',
             'relative topic names not made absolute'),
    Mutation('B11', _BAG, '            _flush(self._writer)\n', '',
             'progress lines before the data is on disk'),
]


def _copy_tree(dest):
    ignore = shutil.ignore_patterns('.venv', '.git', '__pycache__', 'results', 'build',
                                    'install', 'log', '*.egg-info')
    shutil.copytree(ROOT, dest, ignore=ignore)


def _run_tests(tree, tests, timeout_s):
    """Return ``(passed, first failure line)`` of ``pytest -x`` on ``tests`` in ``tree``."""
    # No bytecode: a mutation of the same size within the same second as the original
    # would otherwise run from the original's cached .pyc.
    env = dict(os.environ, PYTHONPATH=tree + os.pathsep + os.environ.get('PYTHONPATH', ''),
               PYTHONDONTWRITEBYTECODE='1')
    command = [sys.executable, '-m', 'pytest', '-x', '-q', '-p', 'no:cacheprovider', *tests]
    try:
        result = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True,
                                timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return False, f'timeout after {timeout_s:g} s'
    if result.returncode == 0:
        return True, ''
    failed = re.findall(r'^(?:FAILED|ERROR) (\S+)', result.stdout, re.M)
    return False, failed[0] if failed else result.stdout.strip().splitlines()[-1:]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--only', nargs='+', metavar='KEY', help='run these mutations only')
    parser.add_argument('--list', action='store_true', help='list the mutations and exit')
    parser.add_argument('--timeout-s', type=float, default=600.0,
                        help='a test run longer than this counts as caught (default 600)')
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.key in args.only]
    if args.list:
        for m in chosen:
            print(f'{m.key:4} {m.path}: {m.what}')
        return 0
    with tempfile.TemporaryDirectory(prefix='katana_sm-mutation-') as scratch:
        tree = os.path.join(scratch, 'tree')
        _copy_tree(tree)
        for m in chosen:
            with open(os.path.join(tree, m.path), encoding='utf-8') as stream:
                found = stream.read().count(m.old)
            if found != 1:
                print(f'{m.key}: its snippet occurs {found} times in {m.path}, not once')
                return 2
        for path in sorted({m.path for m in chosen}):
            ok, why = _run_tests(tree, TESTS[path], args.timeout_s)
            if not ok:
                print(f'the unmutated {path} fails its tests ({why}): fix that first')
                return 2
        caught = equivalent = 0
        print('| mutation | file | fault | result | caught by |')
        print('|---|---|---|---|---|')
        for m in chosen:
            target = os.path.join(tree, m.path)
            with open(target, encoding='utf-8') as stream:
                original = stream.read()
            with open(target, 'w', encoding='utf-8') as stream:
                stream.write(original.replace(m.old, m.new))
            started = time.monotonic()
            try:
                ok, why = _run_tests(tree, TESTS[m.path], args.timeout_s)
            finally:
                with open(target, 'w', encoding='utf-8') as stream:
                    stream.write(original)
            caught += not ok
            result = 'survived' if ok else 'caught'
            if m.equivalent:
                equivalent += 1
                result += f' (equivalent: {m.equivalent})'
            print(f'| {m.key} | {os.path.basename(m.path)} | {m.what} | {result} | {why} '
                  f'({time.monotonic() - started:.0f} s) |', flush=True)
        print(f'\n{caught} of {len(chosen)} mutations caught ({equivalent} equivalent)')
    return 0 if caught + equivalent >= len(chosen) else 1


if __name__ == '__main__':
    sys.exit(main())
