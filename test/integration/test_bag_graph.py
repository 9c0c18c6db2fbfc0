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
The demo graph, shortened, recorded while it runs; the bag analysed; the live recorder matched.

One run, a module fixture of under half a minute, with the tool added at step 100
(evaluations at 0, 100, 100 with the tool, 200), recorded at once into an MCAP bag (by
``record_graph``, as ``katana-sm launch --record`` does) and a SQLite one (by a second
recorder beside it): each bag analyses to the live recorder's numbers on its own.
"""

import json
import os

from bag_support import loopback_domain, read_csv, SHORT_YAML, STORE, TEST_DOMAIN_ID
from katana_sm.core.katana import DEFAULT_TOOL_LENGTH_M
from katana_sm.core.strategies import names, STRATEGIES
from katana_sm.experiments.analyze import analyze
from katana_sm.graphs import graph
from katana_sm.ros import bag
from katana_sm.ros.bag_read import _scan_mcap, open_bag
import numpy as np
import pytest
import yaml

pytestmark = [pytest.mark.rclpy, pytest.mark.timeout(180)]

INFINITE = {'sec': 9223372036, 'nsec': 854775807}
#: The tool's step, and the run's end (its evaluations: 0, TOOL, TOOL with the tool, END).
TOOL, END = 100, 200
EVALUATIONS = [(0, False), (TOOL, False), (TOOL, True), (END, True)]


@pytest.fixture(scope='module', autouse=True)
def loopback_bag_domain():
    with loopback_domain() as domain:
        yield domain


@pytest.fixture(scope='module')
def demo_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('demo')
    short = tmp / 'short.yaml'
    short.write_text(SHORT_YAML.format(tool=TOOL, steps=END))
    csv_path = tmp / 'live.csv'
    specs = graph('demo', params_files=[str(short)], csv_path=str(csv_path))
    beside = bag.BagRecorder(tmp / 'sqlite' / 'bag', storage='sqlite3',
                             domain_id=TEST_DOMAIN_ID, progress_s=10.0)
    os.makedirs(tmp / 'mcap')
    os.makedirs(tmp / 'sqlite')
    with beside.running():
        code, stats = bag.record_graph(specs, tmp / 'mcap' / 'bag', storage='mcap',
                                       env={'ROS_DOMAIN_ID': str(TEST_DOMAIN_ID)},
                                       timeout_s=100)
    assert code == 0, 'the graph did not run to its end'
    live = read_csv(csv_path)
    return {storage: {'bag': tmp / storage / 'bag', 'live': live, 'csv': csv_path,
                      'stats': run_stats, 'tmp': tmp / storage, 'storage': storage}
            for storage, run_stats in (('mcap', stats), ('sqlite', beside.stats()))}


@pytest.fixture(scope='module')
def mcap_run(demo_run):
    return demo_run['mcap']


@pytest.fixture(scope='module')
def sqlite_run(demo_run):
    return demo_run['sqlite']


def analysed(run):
    """
    Return the analysis of a recording (into its ``analysis``), made once per module.

    The figures are drawn from the mcap bag only: they come from the same decoded
    messages whatever the storage, and drawing them is most of an analysis's time.
    """
    if 'summary' not in run:
        run['summary'] = analyze(run['bag'], run['tmp'] / 'analysis',
                                 figures=run['storage'] == 'mcap')
    return run['summary']


def check_same_numbers(run, evaluations):
    summary = analysed(run)
    assert summary['warnings'] == [], summary['warnings']
    live = run['live']
    assert [(int(r['step']), r['tool'] == 'True') for r in live[::len(names())]] == evaluations
    assert len(summary['rows']) == len(live)
    for row, ours in zip(live, summary['rows']):
        assert row['missing'] == '0' and int(row['stops']) == 8
        for key in ('mean_m', 'median_m', 'p90_m'):
            assert float(row[key]) == ours[key], (key, row, ours)
    for row, ours in zip(live, summary['rows']):
        # Both take the count reported last before the evaluation's end: no model
        # learns while reaching, and by then the controller's report has arrived.
        assert int(row['neurons']) == ours['neurons'], \
            f"neurons of {row['model']} at step {row['step']}: live {row['neurons']}, " \
            f"bag {ours['neurons']}"
    # And so the CSV analyze writes is the live recorder's, byte for byte.
    with open(run['csv'], encoding='utf-8') as a, \
            open(run['tmp'] / 'analysis' / 'metrics.csv', encoding='utf-8') as b:
        assert b.read() == a.read()
    return summary


def test_the_mcap_bag_of_the_demo_graph_analyses_to_the_live_recorders_numbers(mcap_run):
    summary = check_same_numbers(mcap_run, EVALUATIONS)
    live = {(int(r['step']), r['tool'], r['model']): r for r in mcap_run['live']}
    for model in ('AS', 'DSM', 'RL'):
        cells = summary['models'][model]
        mean = {key: float(live[key + (model,)]['mean_m'])
                for key in ((TOOL, 'False'), (TOOL, 'True'), (END, 'True'))}
        assert cells['error_before_tool_m']['mean'] == mean[(TOOL, 'False')]
        assert cells['error_after_tool_m']['mean'] == mean[(TOOL, 'True')]
        assert cells['error_final_m']['mean'] == mean[(END, 'True')]
    assert summary['storage'] == 'mcap'


def test_the_sqlite3_bag_of_the_demo_graph_analyses_to_the_live_recorders_numbers(sqlite_run):
    summary = check_same_numbers(sqlite_run, EVALUATIONS)
    assert summary['storage'] == 'sqlite3'
    assert os.path.exists(sqlite_run['bag'] / 'bag.db3')


def test_every_topic_of_the_graph_is_in_the_bag_with_the_recorders_count(mcap_run):
    stats = mcap_run['stats']
    with open_bag(mcap_run['bag']) as opened:
        assert opened.warnings == []
        counts = {name: t.count for name, t in opened.topics.items()}
    assert counts == {name: n for name, n in stats['topics'].items() if n}
    for arm in (s.namespace for s in STRATEGIES):
        for topic in ('joint_states', 'hand_position', 'metrics',
                      'forward_velocity_controller/commands'):
            assert counts[f'{arm}/{topic}'] > 0, (arm, topic)
    # 4 evaluations of 8 stops, each with a start and an end event.
    assert counts['/experiment/events'] == 4 * (8 + 2)
    # The live recorder's rows, one per strategy, published at each end.
    assert counts['/metrics'] == 4 * len(STRATEGIES)


def jazzy_profile(durability='volatile'):
    """
    Return the profile a bag holds for a publisher of this graph (reliable, ``durability``).

    Fast DDS does not put a writer's history in the discovery data, so rmw_fastrtps
    reports it as ``unknown`` with depth 0, and rosbag2 stores that; so do we.
    """
    return {'history': 'unknown', 'depth': 0, 'reliability': 'reliable',
            'durability': durability, 'deadline': INFINITE, 'lifespan': INFINITE,
            'liveliness': 'automatic', 'liveliness_lease_duration': INFINITE,
            'avoid_ros_namespace_conventions': False}


def test_the_metadata_has_jazzys_version_qos_profiles_and_type_hashes(mcap_run):
    with open(mcap_run['bag'] / 'metadata.yaml', encoding='utf-8') as stream:
        info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    assert (info['version'], info['storage_identifier']) == (9, 'mcap')
    assert info['relative_file_paths'] == ['bag.mcap']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    events = topics['/experiment/events']['topic_metadata']
    # One profile per publisher, as discovery reported it. The task's events and the
    # arms' hands are transient local, so that a recorder matched late still gets what
    # was sent before (the bag's recorder then reads them so).
    assert events['offered_qos_profiles'] == [jazzy_profile('transient_local')]
    hand = topics['/dsm/hand_position']['topic_metadata']
    assert hand['offered_qos_profiles'] == [jazzy_profile('transient_local')]
    markers = topics['/dsm/markers']['topic_metadata']
    assert markers['offered_qos_profiles'] == [jazzy_profile('transient_local')]
    for entry in topics.values():
        meta = entry['topic_metadata']
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == STORE.hash_rihs01(meta['type'])
    # The MCAP channels carry the same, under the keys Jazzy's MCAP plugin writes.
    scanned, _, problem = _scan_mcap(mcap_run['bag'] / 'bag.mcap')
    assert problem is None
    assert scanned['/dsm/hand_position'].offered_qos_profiles == [
        jazzy_profile('transient_local')]
    assert scanned['/dsm/hand_position'].type_hash == hand['type_description_hash']


def test_the_sqlite3_bag_stores_qos_and_type_hash_in_its_topics_table(sqlite_run):
    import sqlite3
    conn = sqlite3.connect(f"file:{sqlite_run['bag'] / 'bag.db3'}?mode=ro", uri=True)
    try:
        rows = {name: (qos, digest) for name, qos, digest in conn.execute(
            'SELECT name, offered_qos_profiles, type_description_hash FROM topics')}
    finally:
        conn.close()
    qos, digest = rows['/experiment/events']
    assert yaml.safe_load(qos) == [jazzy_profile('transient_local')]
    assert digest == STORE.hash_rihs01('diagnostic_msgs/msg/DiagnosticArray')


# -- what a viewer draws, from the same recording ----------------------------------------------

ARMS = tuple(s.namespace for s in STRATEGIES)


def foreign_messages(bag_dir, topics):
    """Yield ``(topic, message)`` of ``topics`` decoded by rosbags' own reader, not ours."""
    from rosbags.highlevel import AnyReader

    with AnyReader([bag_dir], default_typestore=STORE) as reader:
        connections = [c for c in reader.connections if c.topic in topics]
        for connection, _, raw in reader.messages(connections=connections):
            yield connection.topic, reader.deserialize(raw, connection.msgtype)


def stated_offsets():
    """Return ``{namespace: view.offset}`` as the demo graph gives each controller."""
    offsets = {}
    for spec in graph('demo'):
        values = dict(spec.parameters)
        if 'view.offset' in values:
            offsets[spec.namespace] = np.array(values['view.offset'])
    return offsets


def test_the_markers_decode_with_rosbags_and_put_the_hand_where_hand_position_says(mcap_run):
    from katana_sm.core.katana import KatanaArm

    offsets = stated_offsets()
    assert set(offsets) == set(ARMS)
    topics = {f'{arm}/{leaf}' for arm in ARMS for leaf in ('markers', 'hand_position')}
    hands = {arm: {} for arm in ARMS}
    markers = {arm: [] for arm in ARMS}
    for topic, msg in foreign_messages(mcap_run['bag'], topics):
        arm, _, leaf = topic.rpartition('/')
        if leaf == 'hand_position':
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            hands[arm][stamp] = np.array([msg.point.x, msg.point.y, msg.point.z])
        else:
            markers[arm].extend(msg.markers)
    reach = KatanaArm(DEFAULT_TOOL_LENGTH_M).reach_m
    for arm in ARMS:
        shown = [m for m in markers[arm] if m.ns == 'hand' and m.action == 0]
        stops = [m for m in markers[arm] if m.ns == 'stop_arm' and m.action == 0]
        assert len(shown) > 10 and len(stops) == 4 * 8, (arm, len(shown), len(stops))
        for marker in shown + stops:
            assert marker.header.frame_id == 'world'
            offset = np.array([marker.pose.position.x, marker.pose.position.y,
                               marker.pose.position.z])
            np.testing.assert_array_equal(offset, offsets[arm])
            stamp = marker.header.stamp.sec * 10**9 + marker.header.stamp.nanosec
            # The hand marker's one point; at a stop the arm's line strip ends at the hand.
            point = marker.points[-1]
            world = offset + np.array([point.x, point.y, point.z])
            true = hands[arm][stamp]
            np.testing.assert_allclose(world - offsets[arm], true, rtol=0, atol=1e-9)
            assert np.linalg.norm(world - true) >= 0.5 or not offsets[arm].any()
            assert np.linalg.norm(true) < reach + 0.3


def test_the_learned_clouds_are_in_the_bag_at_each_evaluation(mcap_run):
    topics = {f'{s.namespace}/learned_markers' for s in STRATEGIES if s.learned_points}
    seen = {}
    for topic, msg in foreign_messages(mcap_run['bag'], topics):
        for marker in msg.markers:
            words = dict(w.split('=', 1) for w in marker.text.split())
            if words.get('at') == 'evaluation':
                seen.setdefault(topic, set()).add((int(words['step']), words['tool'],
                                                   marker.ns))
                assert len(marker.points) == int(words['shown'])
                # Nothing is learned before babbling; afterwards every layer has some.
                assert (int(words['shown']) > 0) == (int(words['step']) > 0), words
    assert {(s, t) for s, t, _ in seen['/as/learned_markers']} == \
        {(0, '0'), (TOOL, '0'), (TOOL, '1'), (END, '1')}
    assert {ns for _, _, ns in seen['/as/learned_markers']} == {'learned/categories'}
    # DSM: one cloud per joint's layer.
    assert len({ns for _, _, ns in seen['/dsm/learned_markers']}) == 4
    # COMBINED: its AS's categories and its DSM's four layers.
    assert len({ns for _, _, ns in seen['/combined/learned_markers']}) == 5


def viewer_files():
    """Return ``(topics, fixed frames, TF prefixes)`` the RViz2 and Foxglove files name."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    with open(os.path.join(root, 'config', 'katana_sm.rviz'), encoding='utf-8') as stream:
        rviz = yaml.safe_load(stream)['Visualization Manager']
    with open(os.path.join(root, 'config', 'foxglove_layout.json'), encoding='utf-8') as stream:
        foxglove = json.load(stream)['configById']
    topics, frames, prefixes = set(), {rviz['Global Options']['Fixed Frame']}, set()
    for display in rviz['Displays']:
        for key in ('Topic', 'Description Topic'):
            if key in display:
                topics.add(display[key]['Value'])
        if display.get('TF Prefix'):
            prefixes.add(display['TF Prefix'] + '/')
    for panel_id, panel in foxglove.items():
        if panel_id.startswith('3D!'):
            frames.add(panel['followTf'])
            topics.update(panel['topics'])
            for layer in panel['layers'].values():
                if layer.get('sourceType') == 'topic':
                    topics.add(layer['topic'])
                    prefixes.add(layer['framePrefix'])
                if layer.get('frameId'):
                    frames.add(layer['frameId'])
        elif 'topicPath' in panel:
            topics.add(panel['topicPath'].split('.')[0])
    return topics, frames, prefixes


def test_the_rviz2_and_foxglove_files_name_topics_and_frames_of_the_paper_graph(mcap_run):
    topics, frames, prefixes = viewer_files()
    with open_bag(mcap_run['bag']) as opened:
        recorded = {name for name, t in opened.topics.items() if t.count}
    assert topics and topics <= recorded, topics - recorded
    for arm in ARMS:
        assert {f'{arm}/markers', f'{arm}/robot_description'} <= topics
    # Every marker is in the fixed frame both files use.
    in_bag = {m.header.frame_id for _, msg in foreign_messages(
        mcap_run['bag'], {f'{arm}/markers' for arm in ARMS}) for m in msg.markers}
    assert frames == in_bag == {'world'}
    # A TF prefix per arm of the paper graph, whose description has the base link the
    # static transform of docs/viewing.md names.
    namespaces = {spec.namespace for spec in graph('paper') if spec.namespace}
    assert prefixes == {ns.strip('/') + '/' for ns in namespaces}
    assert prefixes == {a.strip('/') + '/' for a in ARMS}
    for _, msg in foreign_messages(mcap_run['bag'], {f'{arm}/robot_description'
                                                     for arm in ARMS}):
        assert '<link name="katana_base_link">' in msg.data


def test_analyze_draws_a_picture_per_evaluation_and_the_coverage_from_the_markers(mcap_run):
    from katana_sm.experiments.view_figures import _pick, read_views

    summary = analysed(mcap_run)
    out = mcap_run['tmp'] / 'analysis'
    pngs = sorted(os.path.basename(f) for f in summary['files'] if f.endswith('.png'))
    expected = ['coverage.png', 'view_step0.png', f'view_step{TOOL}.png',
                f'view_step{TOOL}_tool.png', f'view_step{END}_tool.png']
    assert set(expected) <= set(pngs)
    for name in expected:
        with open(out / name, 'rb') as stream:
            head = stream.read(8)
        assert head == b'\x89PNG\r\n\x1a\n' and os.path.getsize(out / name) > 20000, name
    # What they are drawn from: every arm's 8 stops of each evaluation, the stop
    # --view-stop names (the last by default), the learned clouds, the paths.
    with open_bag(mcap_run['bag']) as opened:
        arms = read_views(opened, STORE)
    assert sorted(arms) == sorted(ARMS)
    for arm in arms.values():
        assert list(arm.stops) == EVALUATIONS
        stops = arm.stops[(TOOL, False)]
        assert [s.index for s in stops] == list(range(8))
        assert _pick(stops, -1).index == 7 and _pick(stops, 0).index == 0
        assert _pick(stops, 8) is None
        assert len(arm.paths[(TOOL, False)]['target_path']) > 100
    assert [layer for layer, _, _ in arms['/as'].learned[(TOOL, False)]] == ['categories']
    assert len(arms['/dsm'].learned[(TOOL, False)]) == 4 and not arms['/rl'].learned
