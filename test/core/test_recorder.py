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

"""The stop recorder pairs targets with hands by stamp, whatever the arrival order."""

from katana_sm.core.recorder import StopRecorder
import pytest


def test_errors_are_measured_at_the_stop_stamps_in_any_arrival_order():
    rec = StopRecorder(['AS', 'DSM'])
    rec.neurons('AS', 12)
    rec.start(1000, False)
    rec.hand('AS', 10, [0.0, 0.0, 0.0])
    rec.stop(10, [0.0, 0.0, 0.1])          # AS's hand is here, DSM's comes later
    rec.hand('DSM', 10, [0.0, 0.0, 0.05])
    rec.stop(20, [1.0, 0.0, 0.0])
    rec.hand('DSM', 20, [1.0, 0.0, 0.0])
    rec.hand('AS', 20, [0.0, 0.0, 0.0])
    rows = {r['model']: r for r in rec.end()}
    assert rows['AS']['errors_m'] == pytest.approx([0.1, 1.0])
    assert rows['DSM']['errors_m'] == pytest.approx([0.05, 0.0])
    assert rows['AS']['mean_m'] == pytest.approx(0.55)
    assert rows['AS']['neurons'] == 12 and rows['AS']['step'] == 1000
    assert rows['DSM']['missing'] == 0


def test_a_stop_whose_hand_never_came_is_counted_missing():
    rec = StopRecorder(['RL'])
    rec.start(0, True)
    rec.stop(5, [0.0, 0.0, 0.0])
    assert rec.end() == []                  # it may still come
    row = rec.flush()[0]
    assert row['missing'] == 1 and row['mean_m'] is None and row['tool'] is True


def test_stops_outside_an_evaluation_are_ignored():
    rec = StopRecorder(['AS'])
    rec.stop(5, [0.0, 0.0, 0.0])
    assert rec.end() == []


def test_an_arm_already_measured_is_not_measured_again_while_another_lags():
    rec = StopRecorder(['a', 'b'])
    rec.start(0, False)
    rec.hand('a', 1, [1.0, 0.0, 0.0])
    rec.stop(1, [0.0, 0.0, 0.0])
    rec.hand('a', 2, [2.0, 0.0, 0.0])
    rec.stop(2, [0.0, 0.0, 0.0])
    rec.hand('b', 1, [0.0, 3.0, 0.0])
    rec.hand('b', 2, [0.0, 4.0, 0.0])
    rows = {r['model']: r['errors_m'] for r in rec.end()}
    assert rows == {'a': [1.0, 2.0], 'b': [3.0, 4.0]}


def real_time_run(rec, offsets_ns, period_ns=10_000_000, stops=4):
    """
    Feed ``rec`` a real-time evaluation: hands every period on each arm's own clock.

    The arm ``k``'s samples are stamped ``offsets_ns[k]`` after the conductor's period
    marks; the hand sits at ``(stamp_s, 0, 0)`` so an error tells which sample was used.
    Stop ``s`` ends at the conductor's mark ``10 * (s + 1)``; its target is the origin.
    """
    rec.start(0, False)
    for t in range(10 * stops + 1):
        for arm, offset in offsets_ns.items():
            stamp = t * period_ns + offset
            rec.hand(arm, stamp, [stamp * 1e-9, 0.0, 0.0])
        if t % 10 == 0 and t:
            rec.stop(t * period_ns, [0.0, 0.0, 0.0])
    rows = rec.end()
    # The end event came before the samples after the last stop: they settle it.
    for arm, offset in offsets_ns.items():
        rows += rec.hand(arm, (10 * stops + 1) * period_ns + offset, [9.0, 0.0, 0.0])
    return {r['model']: r for r in rows + rec.flush()}


def test_in_real_time_a_stop_is_measured_with_the_hand_sample_nearest_its_stamp():
    # In real time no hand sample carries a stop's exact stamp.
    rows = real_time_run(StopRecorder(['AS', 'DSM']), {'AS': 3_000_000, 'DSM': 7_000_000})
    for model, nearest in (('AS', 0.003), ('DSM', -0.003)):
        row = rows[model]
        assert (row['stops'], row['missing']) == (4, 0), row
        # Stop s at 0.1 (s + 1) s: AS's sample 3 ms after it, DSM's 3 ms before.
        assert row['errors_m'] == pytest.approx([0.1 * (s + 1) + nearest for s in range(4)])


def test_a_hand_sample_further_than_the_tolerance_does_not_measure_the_stop():
    # Without interpolation across gaps, the tolerance alone decides.
    rows = real_time_run(StopRecorder(['AS'], tolerance_s=0.002, max_gap_s=0),
                         {'AS': 3_000_000})
    assert (rows['AS']['missing'], rows['AS']['mean_m']) == (4, None)
    # Each missing stop says how far the samples on either side were: 7 ms and 3 ms.
    assert [(i, round(b, 6), round(a, 6)) for i, b, a in rows['AS']['gaps']] == \
        [(i, 0.007, 0.003) for i in range(4)]
    rows = real_time_run(StopRecorder(['AS'], tolerance_s=0.003, max_gap_s=0),
                         {'AS': 3_000_000})
    assert (rows['AS']['missing'], rows['AS']['bridged'], rows['AS']['gaps']) == (0, 0, [])


def stalled_run(rec, stall_ns, stop_ns=1_000_000_000, period_ns=20_000_000):
    """
    Feed ``rec`` an arm at 50 Hz whose process was held back for ``stall_ns`` around a stop.

    The hand sits at ``(stamp_s, 0, 0)``; the stall is centred on the stop, so no sample
    lies within half of it on either side. Return the evaluation's row.
    """
    rec.start(0, False)
    half = stall_ns // 2
    t = stop_ns - 25 * period_ns
    while t <= stop_ns + 25 * period_ns:
        if not stop_ns - half < t < stop_ns + half:
            rec.hand('a', t, [t * 1e-9, 0.0, 0.0])
        if t == stop_ns - 5 * period_ns:
            rec.stop(stop_ns, [0.0, 0.0, 0.0])
        t += period_ns
    rows = rec.end() + rec.flush()
    assert len(rows) == 1
    return rows[0]


def test_a_stop_in_a_gap_of_the_hand_stream_is_measured_by_interpolating_across_it():
    # On a loaded machine an arm's process may publish nothing for a few periods; the
    # stop falls in the gap, 150 ms wide here, with no sample within the 50 ms tolerance.
    row = stalled_run(StopRecorder(['a']), 150_000_000)
    assert (row['missing'], row['bridged'], row['gaps']) == (0, 1, [])
    # The samples on either side are 80 ms before and after the stop at 1 s: the hand
    # interpolated at the stop's stamp is 1 s along x, its distance to the origin.
    assert row['errors_m'] == pytest.approx([1.0], abs=1e-12)
    # The nearest sample, within the tolerance, is still preferred where there is one.
    row = stalled_run(StopRecorder(['a']), 60_000_000)
    assert (row['missing'], row['bridged']) == (0, 0)
    assert row['errors_m'] == pytest.approx([0.96])


def test_a_gap_wider_than_the_largest_bridged_leaves_the_stop_missing_saying_how_wide():
    row = stalled_run(StopRecorder(['a'], max_gap_s=0.1), 150_000_000)
    assert (row['missing'], row['bridged'], row['mean_m']) == (1, 0, None)
    (index, before, after), = row['gaps']
    assert (index, before, after) == (0, pytest.approx(0.08), pytest.approx(0.08))
    # Nor is a stop bridged past the last sample an arm sent.
    rec = StopRecorder(['a'])
    rec.start(0, False)
    rec.hand('a', 900_000_000, [1.0, 0.0, 0.0])
    rec.stop(1_000_000_000, [0.0, 0.0, 0.0])
    rec.end()
    row, = rec.flush()
    assert (row['missing'], row['gaps']) == (1, [(0, pytest.approx(0.1), None)])


def test_a_negative_largest_gap_is_refused():
    with pytest.raises(ValueError, match='max_gap_s'):
        StopRecorder(['a'], max_gap_s=-1)


def test_a_stop_waits_for_a_sample_after_its_stamp_which_may_be_nearer():
    rec = StopRecorder(['a'], tolerance_s=0.01)
    rec.start(0, False)
    rec.hand('a', 990, [1.0, 0.0, 0.0])
    rec.stop(1000, [0.0, 0.0, 0.0])
    rec.hand('a', 1004, [2.0, 0.0, 0.0])   # nearer than the one before
    rec.hand('a', 1001, [9.0, 0.0, 0.0])   # out of order: the stop is settled already
    assert rec.end()[0]['errors_m'] == [2.0]


def test_of_two_samples_as_near_the_earlier_measures_and_the_last_stop_settles_at_the_end():
    rec = StopRecorder(['a'], tolerance_s=0.01)
    rec.start(0, False)
    rec.hand('a', 995, [1.0, 0.0, 0.0])
    rec.hand('a', 1005, [2.0, 0.0, 0.0])
    rec.stop(1000, [0.0, 0.0, 0.0])
    rec.stop(2000, [0.0, 0.0, 0.0])        # its hand after it never comes
    rec.hand('a', 1998, [3.0, 0.0, 0.0])
    assert rec.end() == []
    assert rec.flush()[0]['errors_m'] == [1.0, 3.0]
    assert rec.flush() == [] and len(rec.rows) == 1


def test_a_negative_tolerance_is_refused():
    with pytest.raises(ValueError, match='tolerance_s'):
        StopRecorder(['a'], tolerance_s=-0.1)


def test_a_hand_sample_arriving_after_the_end_event_still_measures_the_last_stop():
    # A loaded arm's samples may come in after the task has ended the evaluation.
    rec = StopRecorder(['a', 'b'], tolerance_s=0.01)
    rec.start(0, False)
    rec.hand('a', 1000, [1.0, 0.0, 0.0])
    rec.stop(1000, [0.0, 0.0, 0.0])
    assert rec.end() == []
    rows = rec.hand('b', 1002, [2.0, 0.0, 0.0])
    assert {r['model']: r['errors_m'] for r in rows} == {'a': [1.0], 'b': [2.0]}


def test_an_arm_that_went_quiet_is_given_up_once_the_others_are_well_past_the_stop():
    rec = StopRecorder(['a', 'dead'], tolerance_s=0.01)
    rec.start(0, False)
    rec.stop(1_000_000_000, [0.0, 0.0, 0.0])
    assert rec.end() == []
    assert rec.hand('a', 1_000_000_000, [1.0, 0.0, 0.0]) == []
    assert rec.hand('a', 1_500_000_000, [1.0, 0.0, 0.0]) == []
    rows = {r['model']: r for r in rec.hand('a', 2_100_000_000, [1.0, 0.0, 0.0])}
    assert rows['a']['errors_m'] == [1.0] and rows['dead']['missing'] == 1


def test_an_arm_matched_late_has_its_first_stops_measured_when_its_history_comes():
    # Lock-step on a loaded machine: the recorder matched one arm's hand stream late, so
    # the others' simulated time ran seconds past the first stops before that arm's
    # transient-local history came, in one burst. Its stops are still measured (a run
    # of the paper's graph lost 5 of AS's 8 stops at step 0 when a stop was given up as
    # soon as the others were 1 s past it).
    rec = StopRecorder(['a', 'late'], tolerance_s=0.0)
    rec.start(0, False)
    stops = [i * 300_000_000 for i in range(8)]  # 0.3 s apart, 2.1 s in all
    t = 0
    for stamp in stops:
        while t <= stamp:
            rec.hand('a', t, [1.0, 0.0, 0.0])
            t += 10_000_000
        rec.stop(stamp, [0.0, 0.0, 0.0])
    assert rec.end() == []
    assert rec.hand('a', stops[-1] + 500_000_000, [1.0, 0.0, 0.0]) == []
    rows = []
    for u in range(0, stops[-1] + 10_000_000, 10_000_000):  # the history, in order
        rows += rec.hand('late', u, [2.0, 0.0, 0.0])
    rows = {r['model']: r for r in rows}
    assert rows['late']['missing'] == 0 and rows['late']['errors_m'] == [2.0] * 8
    assert rows['a']['errors_m'] == [1.0] * 8


def test_the_next_evaluation_closes_the_one_still_waiting():
    rec = StopRecorder(['a'], tolerance_s=0.01)
    rec.start(0, False)
    rec.hand('a', 995, [1.0, 0.0, 0.0])
    rec.stop(1000, [0.0, 0.0, 0.0])
    assert rec.end() == []
    rows = rec.start(100, False)
    assert [r['errors_m'] for r in rows] == [[1.0]] and rows[0]['step'] == 0


def test_a_stop_a_quarter_into_a_gap_as_wide_as_the_largest_bridged_is_a_quarter_along():
    rec = StopRecorder(['a'], max_gap_s=1.0)
    rec.start(0, False)
    rec.hand('a', 0, [0.0, 0.0, 0.0])
    rec.stop(250_000_000, [0.0, 0.0, 0.0])
    rec.hand('a', 1_000_000_000, [1.0, 0.0, 0.0])
    row, = rec.end()
    assert (row['missing'], row['bridged']) == (0, 1)
    assert row['errors_m'] == pytest.approx([0.25], abs=1e-12)


def test_only_the_last_history_samples_of_an_arm_are_kept():
    rec = StopRecorder(['a'], history=2)
    rec.start(0, False)
    for second in range(4):
        rec.hand('a', second * 1_000_000_000, [float(second), 0.0, 0.0])
    rec.stop(0, [0.0, 0.0, 0.0])  # its sample is gone: 0 s is before the two kept
    rec.stop(3_000_000_000, [0.0, 0.0, 0.0])
    row, = rec.end()
    assert (row['stops'], row['missing'], row['errors_m']) == (2, 1, [3.0])
