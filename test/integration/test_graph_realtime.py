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
The paper's graph, shortened, in real time: every stop measured, numbers like lock-step's.

The protocol ``SHORT`` of ``test_graph_learning`` (600 babbling steps, evaluations at 0, 300
and 600 of 240 iterations and 8 stops), every node on its own timer at 50 Hz as the
graph's launch arguments put it (``mode:=realtime rate_hz:=50``), the recorder
measuring each stop with the hand sample nearest its stamp (within 0.05 s).

Real time is not lock-step: a command may land a period late or be held a period
longer, so the models learn from a slightly different stream than the harness's. The
bounds below come from 17 runs on this 2-core machine while other engineers' tests
ran (load 7 to 14), at 100 and 50 Hz, after the controller stopped pairing a posture
with the previous period's hand, against the harness on the same seed as it was then
(AS 41 and 69 neurons, 47.9 mm at 300 and 600 steps; DSM 81 and 117 neurons, 15.5 mm;
since the wrist-pitch fix it gives AS 35 and 75 neurons, 43.6 mm; DSM 64 and 98
neurons, 92.3 mm; COMBINED 99 and 173, 51.3 and 46.6 mm; the bounds are relative):

- AS: neurons 36-43 and 64-75 (-12 % to +9 %), error 36.9-61.3 mm (-23 % to +28 %);
- DSM: neurons 73-117 and 114-173 (-10 % to +48 %), half the runs exactly 81 at 300;
  error 13.9-40 mm, and 57-207 mm in one run at load 14 and 100 Hz, where its
  open-loop prediction is the most sensitive to a late command; since the wrist-pitch
  fix, lost at step 600 in two runs of about 30 (388.0 and 390.3 mm);
- RL (in real time the controller's count of cycles, which keys its trial generator,
  is not the harness's step, so it draws other numbers): 39-464 mm per evaluation,
  against 30-481 mm for the harness over seeds 0-9;
- stops: up to 4 of 72 missing while the arm kept only 10 hand samples for a
  lagging recorder, none in the 12 runs since it keeps 1000; then 4 in a CI run
  (70.7 s of wall time, twice this machine's unloaded 34 s), where a loaded machine
  holds an arm's process back for longer than twice the tolerance around a stop
  (measured here with six such graphs at once: 27-38 gaps of 80-334 ms in each arm's
  stream per run). Since the recorder interpolates across a gap of up to 0.5 s, a
  stop goes missing only in a longer one, which the recorder's warning measures;
- COMBINED (added later: until then its controller was left in lock-step by this
  file's params file, which named the controllers one by one, against an arm in real
  time, and learned 211 and 378 neurons, reaching at 445.8 and 142.0 mm; the launch
  argument now sets every node): 98-102 and 168-179 neurons, 36.6-58.2 mm, in 3 runs.

So the test asks for every row with all its stops (two missing at most over the run),
step 0 (nothing learned) within 5 % of the harness, AS within 20 % (neurons) and
35 % (error), DSM within -30 %/+60 % (neurons) and, at its better learned evaluation,
below a third of its step-0 error and at most 4x the harness's (each evaluation
within the harness's range over 20 seeds, widened by half: DSM can be lost at one
evaluation, as in the harness), COMBINED as DSM (neurons, and at most 4x the
harness's error), and RL within the harness's range over 20 seeds, widened by half.
Each bound fails for a run that measures nothing, learns nothing or learns out of step
badly; none is a speed target.
"""

import signal

from katana_sm.core.strategies import names
from katana_sm.experiments import katana
from katana_sm.experiments.katana import make_config, run_seed
import numpy as np
import pytest
from test_graph_learning import EVALUATIONS, run_paper_graph, SHORT, SHORT_YAML, task_yaml

# Child processes are involved: fail rather than hang if one never answers. (Its bounds
# are timed: as every test of this folder, it is marked realtime by test/conftest.py.)
pytestmark = pytest.mark.timeout(600)

RATE_HZ = 50.0
#: Every arm, controller, the babbling and the task on its own timer at :data:`RATE_HZ`,
#: as a user asks for it: ``katana-sm launch paper mode:=realtime rate_hz:=50``.
REALTIME = {'mode': 'realtime', 'rate_hz': str(RATE_HZ)}


@pytest.fixture(scope='module')
def realtime_run(tmp_path_factory, loopback_node_domain):
    return run_paper_graph(tmp_path_factory.mktemp('graph_rt'),
                           {'short.yaml': SHORT_YAML}, timeout_s=300.0, arguments=REALTIME)


def harness_config(seed=0):
    return make_config(dict(SHORT, **{'eval.static_targets': 2, 'eval.static_steps': 2,
                                      'seed': seed}))


def harness_evaluations(seed=0):
    config = harness_config(seed)
    return {(ev['step'], model): (ev['neurons'][model], float(np.mean(ev['errors'][model])))
            for ev in run_seed(config)['evaluations'] for model in names()}


@pytest.fixture(scope='module')
def harness():
    return harness_evaluations(0)


def rows_by_key(realtime_run):
    return {(int(r['step']), r['model']): r for r in realtime_run['rows']}


def test_the_real_time_graph_runs_to_its_end_and_every_stop_is_measured(realtime_run):
    assert realtime_run['code'] == 0, realtime_run['logs']['reaching_task']
    rows = rows_by_key(realtime_run)
    assert sorted(rows) == sorted((s, m) for s in EVALUATIONS for m in names())
    assert all(r['stops'] == '8' and r['mean_m'] != '' for r in rows.values()), rows
    missing = sum(int(r['missing']) for r in rows.values())
    bridged = sum(int(r['bridged']) for r in rows.values())
    print(f'real time: {missing} of {8 * len(rows)} stops missing, {bridged} measured across '
          f"a gap in the hand stream, {realtime_run['wall_s']:.1f} s")
    # The recorder's warnings say, for each missing stop, how far the samples around it were.
    warnings = [line for line in realtime_run['logs']['metrics_recorder'].splitlines()
                if 'missing: no hand sample' in line]
    assert len(warnings) == missing, warnings
    assert missing <= 2, warnings


def test_real_time_learns_as_the_lock_step_harness_does_within_stated_bounds(
        realtime_run, harness):
    rows = rows_by_key(realtime_run)
    for (step, model), row in sorted(rows.items()):
        neurons, error = harness[(step, model)]
        print(f'{model} step {step}: real time {row["neurons"]} neurons, '
              f'{1000 * float(row["mean_m"]):.1f} mm ({row["missing"]} missing); '
              f'lock-step {neurons}, '
              f'{1000 * error:.1f} mm')
    for model in ('AS', 'DSM'):
        assert float(rows[(0, model)]['mean_m']) == pytest.approx(harness[(0, model)][1],
                                                                  rel=0.05)
    for step in EVALUATIONS[1:]:
        neurons, error = harness[(step, 'AS')]
        assert int(rows[(step, 'AS')]['neurons']) == pytest.approx(neurons, rel=0.2)
        assert float(rows[(step, 'AS')]['mean_m']) == pytest.approx(error, rel=0.35)
        neurons, error = harness[(step, 'DSM')]
        assert 0.7 * neurons <= int(rows[(step, 'DSM')]['neurons']) <= 1.6 * neurons
        neurons, error = harness[(step, 'COMBINED')]
        assert 0.7 * neurons <= int(rows[(step, 'COMBINED')]['neurons']) <= 1.6 * neurons
        assert float(rows[(step, 'COMBINED')]['mean_m']) <= 4 * error


def test_real_time_dsm_learns_and_stays_within_the_harness_distribution(
        realtime_run, harness):
    # DSM's error does not fall steadily: in the harness, from one evaluation to the next,
    # it rises for some seeds (seed 4: 76.6 then 170.0 mm), and real time learns from a
    # slightly different stream, as another seed would. So: its better learned
    # evaluation within the bounds of seed 0 (below a third of step 0, at most 4x the
    # harness's error), and each within the harness's range over 20 seeds, widened by
    # half, as RL's. Two runs out of about 30 had DSM lost at step 600 (388.0 and
    # 390.3 mm, a p90 of 722 mm, against 92.3 mm for seed 0 and at most 350.5 mm over
    # the 20 seeds).
    rows = rows_by_key(realtime_run)
    dsm = {step: float(rows[(step, 'DSM')]['mean_m']) for step in EVALUATIONS[1:]}
    best = min(dsm, key=dsm.get)
    assert dsm[best] < float(rows[(0, 'DSM')]['mean_m']) / 3, dsm
    assert dsm[best] <= 4 * harness[(best, 'DSM')][1], dsm
    seeds = [harness] + [harness_evaluations(seed) for seed in range(1, 20)]
    high = 1.5 * max(h[(step, 'DSM')][1] for h in seeds for step in EVALUATIONS[1:])
    assert all(error <= high for error in dsm.values()), (dsm, high)


def harness_rl_errors(seed):
    """
    Return RL's mean error (m) at each of :data:`EVALUATIONS` of the harness's ``seed``.

    RL learns nothing from babbling: the harness builds it afresh for each evaluation,
    with that trial's generator, so its errors need no babbling (a twentieth of the
    seed's time; the test checks seed 0 against the whole run).
    """
    config = harness_config(seed)
    arm, _, tasks = katana.seed_tasks(config, seed)
    errors = katana._evaluate_model(config, arm, tasks['sequences'], 'RL', None,
                                    [(step, False) for step in EVALUATIONS], seed)
    return [float(np.mean(row)) for row in errors]


def test_real_time_rl_is_within_the_harness_distribution(realtime_run, harness):
    seeds = [harness_rl_errors(seed) for seed in range(20)]
    assert seeds[0] == [harness[(step, 'RL')][1] for step in EVALUATIONS]
    pooled = [error for errors in seeds for error in errors]
    low, high = 0.5 * min(pooled), 1.5 * max(pooled)
    rows = rows_by_key(realtime_run)
    for step in EVALUATIONS:
        row = rows[(step, 'RL')]
        assert row['neurons'] == '0'
        assert low <= float(row['mean_m']) <= high, (step, row, low, high)


def hold_back(label, held_s, running_s, seed=0):
    """
    Return a meddler that stops node ``label``'s process for ``held_s`` again and again.

    Between two holds the process runs for a time drawn uniformly from ``running_s``
    (a seeded generator): a fixed period would lock onto the task's stops, which come
    every 0.6 s, and put all of them, or none, in the gaps.
    """
    def meddle(nodes, done):
        rng = np.random.default_rng(seed)
        node = next(n for n in nodes if n.spec.label == label)
        while not done.wait(rng.uniform(*running_s)):
            node.signal(signal.SIGSTOP)
            try:
                done.wait(held_s)
            finally:
                node.signal(signal.SIGCONT)
    return meddle


#: The held-back run measures stops, not learning: :data:`SHORT`'s three evaluations of
#: 8 stops, with 30 babbling steps between them instead of 300 (11 s less of real time).
HELD_BACK = dict(SHORT, **{'steps': 60, 'eval.every': 30})
HELD_BACK_EVALUATIONS = (0, 30, 60)
HELD_BACK_YAML = task_yaml(HELD_BACK) + """
/metrics_recorder:
  ros__parameters:
    stop_tolerance_s: 0.02
    stop_max_gap_s: 1.0
"""


@pytest.fixture(scope='module')
def held_back_run(tmp_path_factory, loopback_node_domain):
    # The DSM arm's process is held back 200 ms at a time, running 40-100 ms in
    # between (as a loaded machine does, longer and more often): with the recorder's
    # tolerance at one period (20 ms), 11-16 of DSM's 24 stops fall in a gap of its
    # hand stream with no sample that near. Two holds with the shortest run between
    # them make a 0.44 s gap before any scheduling delay, so the widest gap bridged is
    # 1 s here, not the default 0.5 s, which a loaded machine's delays can pass.
    # Only the DSM arm runs: the other arms' rows are the other run's (and a third of the
    # processes is a third of the CPU).
    return run_paper_graph(tmp_path_factory.mktemp('graph_held'),
                           {'held_back.yaml': HELD_BACK_YAML}, timeout_s=300.0,
                           meddle=hold_back('dsm/arm_sim', 0.2, (0.04, 0.1)), arms=['/dsm'],
                           arguments=REALTIME)


def test_a_stop_in_a_gap_of_a_held_back_arms_hand_stream_is_still_measured(held_back_run):
    assert held_back_run['code'] == 0, held_back_run['logs']['reaching_task']
    rows = rows_by_key(held_back_run)
    assert sorted(rows) == [(s, 'DSM') for s in HELD_BACK_EVALUATIONS]
    dsm = [rows[(step, 'DSM')] for step in HELD_BACK_EVALUATIONS]
    bridged = sum(int(r['bridged']) for r in dsm)
    missing = sum(int(r['missing']) for r in rows.values())
    print(f'held back: DSM {bridged} of {8 * len(dsm)} stops measured across a gap, '
          f'{missing} missing in all')
    assert all(r['missing'] == '0' and r['mean_m'] != '' for r in dsm), dsm
    assert bridged >= 6, dsm
