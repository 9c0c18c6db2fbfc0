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

"""``katana-sm analyze`` on bags written here with plain rosbags: numbers and refusals."""

import csv
import json
import os
import shutil
import subprocess
import sys

from bag_support import diagnostics, ROOT, STORE, synthetic_run, write_bag
from katana_sm.experiments.analyze import AnalysisError, analyze, analyze_main
from katana_sm.ros.bag_read import BagError, open_bag
import numpy as np
import pytest


@pytest.fixture(scope='module')
def run():
    return synthetic_run()


def event_indices(messages, kind):
    """Return the indices of the ``kind`` events (start, stop, end) in ``messages``."""
    out = []
    for i, (topic, _, data) in enumerate(messages):
        if topic == '/experiment/events':
            msg = STORE.deserialize_cdr(data, 'diagnostic_msgs/msg/DiagnosticArray')
            if {kv.key: kv.value for kv in msg.status[0].values}['event'] == kind:
                out.append(i)
    return out


def by_key(rows):
    return {(r['step'], r['tool'], r['model']): r for r in rows}


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_the_error_at_every_stop_is_the_hand_to_target_distance(tmp_path, run, storage):
    messages, expected = run
    bag = write_bag(tmp_path / 'bag', messages, storage)
    summary = analyze(bag, tmp_path / 'out', figures=False)
    rows = by_key(summary['rows'])
    assert set(rows) == {(e['step'], e['tool'], e['model']) for e in expected}
    for e in expected:
        row = rows[(e['step'], e['tool'], e['model'])]
        assert row['errors_m'] == pytest.approx(e['errors_m'], abs=1e-15)
        assert row['mean_m'] == pytest.approx(np.mean(e['errors_m']), abs=1e-15)
        assert row['p90_m'] == pytest.approx(np.percentile(e['errors_m'], 90), abs=1e-15)
        # The neurons are those reported before the evaluation started.
        assert (row['neurons'], row['stops'], row['missing']) == (e['neurons'], 4, 0)
    assert summary['warnings'] == []


def test_a_babbling_report_that_overtakes_the_end_event_does_not_count(tmp_path, run):
    # Babbling starts when an evaluation ends, and a controller's next report (another
    # publisher than the task's) may reach the recorder before the end event does. The
    # evaluation's count is what the controllers reported while reaching, when no model
    # learns: a report from a babbling phase is not it.
    from bag_support import ARMS, MODELS
    messages, expected = list(run[0]), run[1]
    ends = event_indices(messages, 'end')
    assert len(ends) == 4
    for i in reversed(ends):
        t = messages[i][1] - 1
        for arm, model in zip(ARMS, MODELS):
            messages.insert(i, (arm + '/metrics', t, diagnostics(t, model, {
                'neurons': 999, 'phase': 'babble'})))
    summary = analyze(write_bag(tmp_path / 'bag', messages), tmp_path / 'out', figures=False)
    rows = by_key(summary['rows'])
    assert {k: r['neurons'] for k, r in rows.items()} == {
        (e['step'], e['tool'], e['model']): e['neurons'] for e in expected}


REAL_TIME_OFFSETS_NS = (3_000_000, -4_000_000, 2_000_000)


def test_a_real_time_bag_is_measured_with_the_hand_sample_nearest_each_stop(tmp_path):
    # In real time hands carry the arm's clock, stops the conductor's: on main every
    # stop of such a bag went missing.
    messages, expected = synthetic_run(hand_offsets_ns=REAL_TIME_OFFSETS_NS)
    bag = write_bag(tmp_path / 'bag', messages)
    rows = by_key(analyze(bag, tmp_path / 'out', figures=False)['rows'])
    for e in expected:
        row = rows[(e['step'], e['tool'], e['model'])]
        assert (row['stops'], row['missing']) == (4, 0), row
        assert row['errors_m'] == pytest.approx(e['errors_m'], abs=1e-15)
    tight = analyze(bag, tmp_path / 'tight', figures=False, tolerance_s=0.001, max_gap_s=0)
    assert all(r['missing'] == 4 and r['mean_m'] is None for r in tight['rows'])
    assert tight['config']['stop_tolerance_s'] == 0.001
    assert tight['config']['stop_max_gap_s'] == 0
    # By default a stop with no sample that near is interpolated between its neighbours;
    # DSM's samples come 4 ms before each stop, so its last stop of an evaluation has no
    # sample after it before the next evaluation closes it: missing, with no sample after.
    bridged = analyze(bag, tmp_path / 'bridged', figures=False, tolerance_s=0.001)
    expected = {'AS': (0, 4, []), 'RL': (0, 4, []), 'DSM': (1, 3, [(3, 0.004, None)])}
    for r in bridged['rows']:
        gaps = [(i, round(before, 9), after) for i, before, after in r['gaps']]
        assert (r['missing'], r['bridged'], gaps) == expected[r['model']], r
    with open(tmp_path / 'bridged' / 'metrics.csv', newline='') as stream:
        assert sorted({(r['model'], r['bridged']) for r in csv.DictReader(stream)}) == \
            [('AS', '4'), ('DSM', '3'), ('RL', '4')]


def test_the_live_recorders_feed_and_the_bag_analysis_give_the_same_rows(tmp_path):
    from katana_sm.metrics_feed import MetricsFeed
    from bag_support import ARMS

    messages, _ = synthetic_run(hand_offsets_ns=REAL_TIME_OFFSETS_NS)
    live = MetricsFeed(ARMS)
    live_rows = []
    for topic, _, data in messages:
        if topic == '/experiment/events':
            event = STORE.deserialize_cdr(data, 'diagnostic_msgs/msg/DiagnosticArray')
            live_rows += live.event(event)
        elif topic.endswith('/hand_position'):
            live_rows += live.hand(topic.rpartition('/')[0],
                                   STORE.deserialize_cdr(data, 'geometry_msgs/msg/PointStamped'))
        else:
            live.metrics(topic.rpartition('/')[0],
                         STORE.deserialize_cdr(data, 'diagnostic_msgs/msg/DiagnosticArray'))
    live_rows += live.flush()
    bag = write_bag(tmp_path / 'bag', messages)
    assert analyze(bag, tmp_path / 'out', figures=False)['rows'] == live_rows


@pytest.mark.parametrize('option', ['--stop-tolerance', '--stop-max-gap'])
def test_a_negative_stop_duration_is_refused_naming_the_option(capsys, option):
    with pytest.raises(SystemExit):
        analyze_main(['some.bag', '--out', 'x', option, '-1'])
    assert option in capsys.readouterr().err


def test_the_summary_has_reproduces_form_with_before_after_and_final(tmp_path, run):
    messages, expected = run
    summary = analyze(write_bag(tmp_path / 'bag', messages), tmp_path / 'out')
    with open(tmp_path / 'out' / 'summary.json', encoding='utf-8') as stream:
        written = json.load(stream)
    for key in ('experiment', 'seeds', 'protocol', 'measure', 'models', 'per_seed',
                'wall_time_s', 'config'):
        assert key in written, key
    assert set(written['models']) == {'AS', 'DSM', 'RL'}
    exp = by_key(expected)
    for model in ('AS', 'DSM', 'RL'):
        cell = written['models'][model]
        assert cell['error_before_tool_m']['mean'] == pytest.approx(
            np.mean(exp[(100, False, model)]['errors_m']), abs=1e-15)
        assert cell['error_after_tool_m']['mean'] == pytest.approx(
            np.mean(exp[(100, True, model)]['errors_m']), abs=1e-15)
        assert cell['error_final_m']['mean'] == pytest.approx(
            np.mean(exp[(200, True, model)]['errors_m']), abs=1e-15)
        assert cell['neurons_before_tool']['mean'] == exp[(100, False, model)]['neurons']
        assert cell['neurons_final']['mean'] == exp[(200, True, model)]['neurons']
        assert cell['error_before_tool_m']['count'] == 1
        # Lost stops are counted, as reproduce counts them: the stops beyond 50 mm.
        lost = sum(e > 0.05 for e in exp[(200, True, model)]['errors_m'])
        assert cell['lost_final']['mean'] == lost, (model, lost)
    # Errors shrink with each evaluation here, so every model is back within 1.5x its
    # error before the tool at the first evaluation with it: 0 steps after the tool.
    assert written['per_seed']['bag']['DSM']['recovery_steps'] == 0
    assert written['config']['tool']['at_step'] == 100
    names = sorted(os.listdir(tmp_path / 'out'))
    assert names == ['fig7a.png', 'fig7b.png', 'fig8a.png', 'fig8b.png', 'metrics.csv',
                     'summary.json', 'summary.md']
    assert summary['files']


def test_the_lost_distance_is_a_parameter_of_the_analysis(tmp_path, run):
    messages, expected = run
    bag = write_bag(tmp_path / 'bag', messages)
    errors = by_key(expected)[(200, True, 'DSM')]['errors_m']
    lost_m = float(np.median(errors))
    written = analyze(bag, tmp_path / 'out', lost_m=lost_m, figures=False)
    assert written['config']['eval']['lost_m'] == lost_m
    assert written['models']['DSM']['lost_final']['mean'] == sum(e > lost_m for e in errors)


def test_a_bag_from_another_recorder_without_type_hashes_and_compressed_chunks_is_read(
        tmp_path, run):
    messages, _ = run
    ours = analyze(write_bag(tmp_path / 'ours', messages), tmp_path / 'a', figures=False)
    # Metadata version 8 (no type hash, QoS as a YAML string) and zstd-compressed chunks.
    theirs = analyze(write_bag(tmp_path / 'theirs', messages, version=8, compressed=True),
                     tmp_path / 'b', figures=False)
    assert [r['mean_m'] for r in theirs['rows']] == [r['mean_m'] for r in ours['rows']]
    assert theirs['warnings'] == []


def test_a_bag_without_a_needed_topic_is_an_error_naming_the_topic(tmp_path, run):
    messages, _ = run
    kept = [m for m in messages if m[0] != '/dsm/hand_position']
    with pytest.raises(AnalysisError, match='no topic /dsm/hand_position'):
        analyze(write_bag(tmp_path / 'bag', kept), tmp_path / 'out')


def test_a_topic_of_another_message_type_is_refused_naming_the_type(tmp_path, run):
    messages, _ = run
    text = STORE.types['std_msgs/msg/String'](data='start')
    foreign = [(t, s, STORE.serialize_cdr(text, 'std_msgs/msg/String')
                if t == '/experiment/events' else d) for t, s, d in messages]
    bag = write_bag(tmp_path / 'bag', foreign, types={'/experiment/events': 'std_msgs/msg/String'})
    with pytest.raises(AnalysisError, match=r'/experiment/events carries std_msgs/msg/String'):
        analyze(bag, tmp_path / 'out')


def test_a_type_of_the_same_name_but_another_definition_is_refused_naming_its_hash(
        tmp_path, run):
    messages, _ = run
    other = 'RIHS01_' + '0' * 64
    bag = write_bag(tmp_path / 'bag', messages, hashes={
        '/as/hand_position': ('float32 x\nfloat32 y\n', other)})
    with pytest.raises(AnalysisError, match=f'geometry_msgs/msg/PointStamped with type hash '
                                            f'{other}'):
        analyze(bag, tmp_path / 'out')


def test_a_bag_with_no_complete_evaluation_is_an_error_saying_so(tmp_path, run):
    messages, _ = run
    cut = messages[:event_indices(messages, 'start')[0] + 4]
    with pytest.raises(AnalysisError, match='no complete evaluation'):
        analyze(write_bag(tmp_path / 'bag', cut), tmp_path / 'out')


@pytest.mark.parametrize('keep_metadata', [True, False])
def test_a_truncated_mcap_bag_is_analysed_as_far_as_it_goes_with_a_warning(
        tmp_path, run, keep_metadata):
    messages, _ = run
    full = analyze(write_bag(tmp_path / 'full', messages), tmp_path / 'a', figures=False)
    # A bag with small chunks, cut inside its last evaluations (as a crash would).
    from katana_sm.ros import bag as bag_module
    from rosbags.rosbag2 import StoragePlugin
    writer = bag_module._writer_class()(tmp_path / 'cut', version=9,
                                        storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {}
    for i, (topic, stamp, data) in enumerate(messages):
        if topic not in conns:
            msgtype = ('geometry_msgs/msg/PointStamped' if topic.endswith('hand_position')
                       else 'diagnostic_msgs/msg/DiagnosticArray')
            conns[topic] = writer.add_connection(topic, msgtype, typestore=STORE)
        writer.write(conns[topic], stamp, data)
        if i % 10 == 9:
            bag_module._flush(writer)
    writer.close()
    mcap = tmp_path / 'cut' / 'cut.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * 0.7)])
    if not keep_metadata:
        os.remove(tmp_path / 'cut' / 'metadata.yaml')
    partial = analyze(tmp_path / 'cut', tmp_path / 'b', figures=False)
    assert partial['warnings'], 'a cut bag must say so'
    assert any('ends inside' in w for w in partial['warnings']), partial['warnings']
    kept = [(r['step'], r['tool'], r['model']) for r in partial['rows']]
    assert 0 < len(kept) < len(full['rows'])
    # What is kept is exactly what the whole bag gives for those evaluations.
    whole = by_key(full['rows'])
    for row in partial['rows']:
        assert row['errors_m'] == whole[(row['step'], row['tool'], row['model'])]['errors_m']


def test_a_recording_cut_during_an_evaluation_leaves_it_out_with_a_warning(tmp_path, run):
    messages, _ = run
    ends = event_indices(messages, 'end')
    summary = analyze(write_bag(tmp_path / 'bag', messages[:ends[1] + 5]), tmp_path / 'out',
                      figures=False)
    assert {r['step'] for r in summary['rows']} == {0, 100}
    assert any('has no end in the bag' in w for w in summary['warnings']), summary['warnings']


def test_an_undecodable_message_is_skipped_with_a_warning(tmp_path, run):
    messages, _ = run
    i = next(i for i, m in enumerate(messages) if m[0] == '/as/metrics')
    broken = list(messages)
    broken[i] = (messages[i][0], messages[i][1], b'\x00\x01\x00\x00\xff\xff')
    summary = analyze(write_bag(tmp_path / 'bag', broken), tmp_path / 'out', figures=False)
    assert any('/as/metrics could not be decoded' in w for w in summary['warnings'])


def test_an_undecodable_marker_array_is_skipped_in_the_view_pictures_with_a_warning(
        tmp_path, run):
    messages, _ = run
    stamp = messages[0][1]
    broken = list(messages) + [('/as/markers', stamp, b'\x00\x01\x00\x00\xff\xff')]
    bag = write_bag(tmp_path / 'bag', broken,
                    types={'/as/markers': 'visualization_msgs/msg/MarkerArray'})
    summary = analyze(bag, tmp_path / 'out')
    assert any('1 message(s) on /as/markers could not be decoded: skipped in the view'
               in w for w in summary['warnings']), summary['warnings']
    # The metrics and figures 7-8 are there; no view picture is drawn from nothing.
    names = {os.path.basename(f) for f in summary['files']}
    assert {'metrics.csv', 'fig7a.png'} <= names and not any('view_' in n for n in names)


def test_a_corrupt_or_absent_bag_is_a_clear_error_and_never_a_traceback(tmp_path, capsys,
                                                                        run):
    garbage = tmp_path / 'garbage'
    garbage.mkdir()
    (garbage / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2\n')
    (garbage / 'garbage.mcap').write_bytes(os.urandom(4096))
    bad_db = tmp_path / 'bad_db'
    bad_db.mkdir()
    (bad_db / 'bad_db.db3').write_bytes(b'SQLite format 3\x00' + os.urandom(2048))
    empty = tmp_path / 'empty'
    empty.mkdir()
    cases = {garbage: 'not an MCAP file', bad_db: 'not a readable SQLite bag',
             empty: 'not a rosbag2 bag', tmp_path / 'nowhere': 'no such bag'}
    for path, reason in cases.items():
        with pytest.raises(BagError, match=reason):
            open_bag(path)
        assert analyze_main([str(path), '--out', str(tmp_path / 'out')]) == 2
        err = capsys.readouterr().err
        assert err.startswith('katana-sm analyze: error: ') and str(path) in err, err
        assert reason in err
    # And through the command line as a user runs it: one line, no traceback.
    done = subprocess.run([sys.executable, '-m', 'katana_sm.experiments.analyze',
                           str(garbage), '--out', str(tmp_path / 'out')],
                          capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, PYTHONPATH=ROOT))
    assert done.returncode == 2
    assert 'Traceback' not in done.stderr and 'not an MCAP file' in done.stderr


def test_the_command_prints_the_table_and_the_warnings(tmp_path, capsys, run):
    messages, _ = run
    bag = write_bag(tmp_path / 'bag', messages[:event_indices(messages, 'start')[1] + 2])
    assert analyze_main([str(bag), '--out', str(tmp_path / 'out'), '--no-figures']) == 0
    out, err = capsys.readouterr()
    assert '| 0 | no | AS | 4 | 0 | 0 |' in out
    assert 'warning: the evaluation at step 100 has no end' in err


def test_a_single_mcap_file_without_its_directory_is_read(tmp_path, run):
    messages, _ = run
    bag = write_bag(tmp_path / 'bag', messages)
    alone = tmp_path / 'alone.mcap'
    shutil.copy(bag / 'bag.mcap', alone)
    summary = analyze(alone, tmp_path / 'out', figures=False)
    assert len(summary['rows']) == 12


def test_events_and_hands_of_unknown_arms_are_ignored(tmp_path, run):
    messages, _ = run
    extra = [('/other/metrics', 1, diagnostics(1, 'X', {'neurons': 5}))]
    summary = analyze(write_bag(tmp_path / 'bag', extra + messages, types={
        '/other/metrics': 'diagnostic_msgs/msg/DiagnosticArray'}), tmp_path / 'out',
        arms=('/as', '/rl'), figures=False)
    assert {r['model'] for r in summary['rows']} == {'AS', 'RL'}


def test_the_hand_topic_can_be_the_vision_graphs_true_hand(tmp_path, run):
    messages, expected = run
    renamed = [(t.replace('/hand_position', '/true_hand_position'), s, d)
               for t, s, d in messages]
    bag = write_bag(tmp_path / 'bag', renamed)
    with pytest.raises(AnalysisError, match='no topic /as/hand_position'):
        analyze(bag, tmp_path / 'a', figures=False)
    summary = analyze(bag, tmp_path / 'b', figures=False, hand='true_hand_position')
    assert [x for r in summary['rows'] for x in r['errors_m']] == pytest.approx(
        [x for e in expected for x in e['errors_m']], abs=1e-15)


def _one_chunk_bag(path, count):
    """Write ``count`` numbered Strings into one uncompressed chunk, as rosbags does."""
    from katana_sm.ros.bag import _writer_class
    from rosbags.rosbag2 import StoragePlugin
    writer = _writer_class()(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection('/count', 'std_msgs/msg/String', typestore=STORE)
    string = STORE.types['std_msgs/msg/String']
    for i in range(count):
        writer.write(conn, 10**9 + i, STORE.serialize_cdr(string(data=str(i)),
                                                          'std_msgs/msg/String'))
    writer.close()
    return path / f'{path.name}.mcap'


def _numbers(bag):
    return [int(STORE.deserialize_cdr(data, 'std_msgs/msg/String').data)
            for _, _, data in bag.messages(['/count'])]


def test_the_chunk_a_cut_falls_in_gives_its_whole_messages_before_the_cut(tmp_path):
    # No library reads into the record a cut falls in: with every message in one
    # chunk, mcap's reader alone would keep none of them.
    mcap = _one_chunk_bag(tmp_path / 'cut', 2000)
    data = mcap.read_bytes()
    cut = len(data) // 2
    mcap.write_bytes(data[:cut])
    with open_bag(tmp_path / 'cut') as bag:
        kept = _numbers(bag)
        assert any('ends inside a record' in w for w in bag.warnings), bag.warnings
    # Every message whose bytes lie wholly before the cut, and none other: the chunk
    # is uncompressed, so each payload is in the file as written.
    string = STORE.types['std_msgs/msg/String']
    payloads = [bytes(STORE.serialize_cdr(string(data=str(i)), 'std_msgs/msg/String'))
                for i in range(2000)]
    whole = [i for i, p in enumerate(payloads) if 0 <= data.find(p) <= cut - len(p)]
    assert kept == whole == list(range(len(whole)))
    assert 0 < len(kept) < 2000


def test_a_file_that_ends_after_a_whole_chunk_without_its_summary_keeps_everything(tmp_path):
    from mcap.stream_reader import StreamReader
    mcap = _one_chunk_bag(tmp_path / 'unclosed', 500)
    data = mcap.read_bytes()
    # Cut where a recorder killed right after a flush leaves it: after the chunk and
    # its message index, before the summary and the footer.
    with open(mcap, 'rb') as stream:
        reader = StreamReader(stream, emit_chunks=True)
        ends = []
        for record in reader.records:
            ends.append((type(record).__name__, stream.tell()))
    end = max(pos for name, pos in ends if name in ('Chunk', 'MessageIndex'))
    mcap.write_bytes(data[:end])
    with open_bag(tmp_path / 'unclosed') as bag:
        assert _numbers(bag) == list(range(500))
        assert any('without the footer' in w for w in bag.warnings), bag.warnings


def one_arm(messages, arm='/dsm', hand='/hand_position'):
    """Keep the events and ``arm``'s messages, its hand on ``hand`` (the hardware graph's)."""
    kept = []
    for topic, stamp, data in messages:
        if topic == arm + '/hand_position':
            kept.append((hand, stamp, data))
        elif topic == '/experiment/events' or topic.startswith(arm + '/'):
            kept.append((topic, stamp, data))
    return kept


@pytest.mark.parametrize('hand', ['/hand_position', '/dsm/hand_position'],
                         ids=['tracker', 'namespaced'])
def test_a_bag_of_one_arm_is_analysed_with_its_figures_and_no_argument(tmp_path, run, hand):
    # The hardware graph's bag: /dsm's controller, the camera tracker's /hand_position.
    messages, expected = run
    bag = write_bag(tmp_path / 'bag', one_arm(messages, hand=hand),
                    types={'/hand_position': 'geometry_msgs/msg/PointStamped'})
    summary = analyze(bag, tmp_path / 'out')
    assert summary['config']['hand_topics'] == {'/dsm': hand}
    rows = by_key(summary['rows'])
    dsm = [e for e in expected if e['model'] == 'DSM']
    assert set(rows) == {(e['step'], e['tool'], 'DSM') for e in dsm}
    for e in dsm:
        assert rows[(e['step'], e['tool'], 'DSM')]['errors_m'] == pytest.approx(
            e['errors_m'], abs=1e-15)
    for name in ('fig7a.png', 'fig7b.png', 'fig8a.png', 'fig8b.png'):
        assert os.path.getsize(tmp_path / 'out' / name) > 1000, name
    with open(tmp_path / 'out' / 'summary.json') as stream:
        assert set(json.load(stream)['config']['arms']) == {'/dsm'}


def test_a_bag_without_any_arm_is_refused_saying_so(tmp_path, run):
    messages, _ = run
    events = [m for m in messages if m[0] == '/experiment/events']
    with pytest.raises(AnalysisError, match='no arm in the bag'):
        analyze(write_bag(tmp_path / 'bag', events), tmp_path / 'out', figures=False)


def test_an_absolute_hand_topic_is_one_arms_only(tmp_path, run):
    messages, _ = run
    with pytest.raises(AnalysisError, match='can be the hand of one arm only'):
        analyze(write_bag(tmp_path / 'bag', messages), tmp_path / 'out', figures=False,
                hand='/hand_position')
