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
Nothing leaves loopback: counted on the wire, in a network namespace of the test's own.

The namespace (``unshare -n``, which needs root) has loopback up and a veth pair that
stands for a LAN: 10.200.0.1/24 on one end and a multicast route on it, as a machine
on a network has. ``tcpdump`` on that end counts the UDP packets while the demo graph
(a shortened protocol) runs on rclpy and is recorded to a bag (``katana-sm launch demo
--record``: every kind of process of ours that joins DDS), then while a graph of 12
participants holds a roll call: there must be none, and the roll call must be
complete. A packet sent there on purpose afterwards must be counted, so a capture
that sees nothing cannot pass for one that saw no traffic. A roll call in which a
participant hit Fast DDS's deadlock at participant deletion (after it had heard all)
is held once more in a namespace of its own, and must then end whole. Both ends of
the veth pair are in the namespace: nothing sent there can reach another machine
either way.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import warnings

from katana_sm.ros import dds_config
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROLL_CALL = os.path.join(ROOT, 'test', 'ros', 'roll_call.py')
PARTICIPANTS = 12
#: Deadlines: the demo takes about 10 s here, a roll call 3 s (a participant gives up
#: listening at 60 s and prints what it heard).
DEMO_DEADLINE_S = 240
ROLL_DEADLINE_S = 90
#: Every phase of the protocol once (babbling, reaching, the tool), each node and the
#: bag recorder in it from start to end; what it learns is not what this test reads.
SHORT_DEMO = """
/reaching_task:
  ros__parameters:
    steps: 100
    eval: {every: 50, iterations: 40, stops: 4}
    tool: {at_step: 50}
"""

pytestmark = [pytest.mark.rclpy, pytest.mark.timeout(600)]


def _missing():
    if os.geteuid() != 0:
        return 'needs root, for a network namespace of its own (unshare -n) and tcpdump'
    for tool in ('unshare', 'ip', 'tcpdump'):
        if shutil.which(tool) is None:
            return f'needs {tool} (apt-get install tcpdump iproute2 util-linux)'
    return None


def _capture(name):
    """Shell lines: start tcpdump on the LAN end into ``name``.pcap, wait until it listens."""
    return textwrap.dedent(f"""
        tcpdump -i lan0 -n -U -w {name}.pcap udp 2> {name}.err &
        echo $! > {name}.pid
        for i in $(seq 100); do grep -q listening {name}.err && break; sleep 0.1; done
    """)


def _count(name):
    return textwrap.dedent(f"""
        sleep 1; kill -INT $(cat {name}.pid); wait $(cat {name}.pid) || true
        tcpdump -r {name}.pcap -n 2>/dev/null > {name}.txt
        echo {name} $(wc -l < {name}.txt) >> counts.txt
    """)


def _roll_call(python, attempt):
    """Shell lines: the roll call's participants, files ``roll<attempt>_<i>.*``."""
    # Each process has a deadline of its own (``timeout``, whose status 124 the tests
    # report by name), so one that never exits fails its test instead of hanging them.
    # ``set +e`` in each subshell: the script's ``set -e`` would otherwise end it at a
    # failing participant before its status is written, and hide which one failed.
    return 'pids=""\n' + ''.join(
        f'(set +e; timeout -k 5 {ROLL_DEADLINE_S} {python} {ROLL_CALL} p{i} {PARTICIPANTS} '
        f'60 > roll{attempt}_{i}.json 2> roll{attempt}_{i}.err; echo $? > roll{attempt}_{i}.rc)'
        f' & pids="$pids $!"\n'
        for i in range(PARTICIPANTS)) + 'wait $pids || true'


def _control_packet(python):
    return (f'{python} -c "import socket; s = socket.socket(socket.AF_INET, '
            "socket.SOCK_DGRAM); s.sendto(b'x', ('239.255.0.1', 7400))\"")


def _in_namespace(work, lines, env):
    """Run ``lines`` in a new network namespace: loopback and a veth pair for a LAN."""
    script = '\n'.join([
        'set -e',
        'ip link set lo up',
        'ip link add lan0 type veth peer name lan1',
        'ip addr add 10.200.0.1/24 dev lan0',
        'ip link set lan0 up', 'ip link set lan1 up',
        'ip route add 224.0.0.0/4 dev lan0',
    ] + lines)
    return subprocess.run(['unshare', '-n', 'sh', '-c', script], cwd=work, env=env,
                          capture_output=True, text=True, timeout=540)


def _counts(work):
    counts = {}
    if (work / 'counts.txt').exists():
        for line in (work / 'counts.txt').read_text().splitlines():
            key, _, value = line.partition(' ')
            counts[key] = value
    return counts


def roll_statuses(work, attempt):
    return {f'p{i}': (work / f'roll{attempt}_{i}.rc').read_text().strip()
            for i in range(PARTICIPANTS)}


def stuck_deleting_the_participant(work, attempt):
    """
    The participants that hit Fast DDS's deadlock at participant deletion, by name.

    Fast DDS 2.14.5 (the Jazzy wheels') can deadlock deleting a participant while one
    of its discovery callbacks runs, common when a whole graph leaves at once: the
    process has done its work, then sits in rclpy's ``destroy_node`` until our teardown
    deadline ends it with status 1 and every stack (docs/middleware.md: "Fast DDS's
    deadlock at participant deletion"; ``interface.one_teardown_at_a_time``). Such a
    participant must still have heard the whole roll call.
    """
    stuck = []
    for name, status in roll_statuses(work, attempt).items():
        err = (work / f'roll{attempt}_{name[1:]}.err').read_text()
        main_thread = err.strip().split('\n\n')[-1]  # faulthandler prints it last
        if (status == '1' and 'Timeout (' in err and 'rclpy/node.py' in main_thread and
                'in destroy_node' in main_thread):
            stuck.append(name)
    return stuck


@pytest.fixture(scope='module')
def namespace_run(tmp_path_factory):
    """Run the demo graph, the roll call and the control packet in a private namespace."""
    reason = _missing()
    if reason:
        pytest.skip(reason)
    work = tmp_path_factory.mktemp('netns')
    (work / 'short.yaml').write_text(SHORT_DEMO)
    python = sys.executable
    # The user's environment, without anything that would keep DDS on loopback for us:
    # the project must do that itself.
    ours = {dds_config.RANGE_ENV, *dds_config.loopback_variables()}
    env = {k: v for k, v in os.environ.items() if k not in ours}
    env.update(PYTHONPATH=ROOT, ROS_DOMAIN_ID='0', PYTHONUNBUFFERED='1')
    result = _in_namespace(work, [
        _capture('demo'),
        f'timeout -k 10 {DEMO_DEADLINE_S} {python} -m katana_sm.cli launch demo '
        '--params short.yaml --out graph --record demo_bag > demo.log 2>&1 '
        '|| echo "demo_exit $?" >> counts.txt',
        _count('demo'),
        _capture('roll0'), _roll_call(python, 0), _count('roll0'),
        _capture('control'), _control_packet(python), _count('control'),
    ], env)
    attempt = 0
    if stuck_deleting_the_participant(work, 0):
        # Once more, in a namespace of its own (its own capture and control packet):
        # the roll call must then come out whole. The first attempt's stacks are kept.
        attempt = 1
        _in_namespace(work, [_capture('roll1'), _roll_call(python, 1), _count('roll1'),
                             _capture('control1'), _control_packet(python),
                             _count('control1')], env)
    return work, result, _counts(work), attempt


def test_the_demo_graph_sends_no_packet_off_loopback(namespace_run):
    work, result, counts, _ = namespace_run
    assert result.returncode == 0, result.stderr
    log = (work / 'demo.log').read_text()
    assert 'demo_exit' not in counts, \
        f'exit status {counts.get("demo_exit")} (124: past its deadline)\n{log}'
    assert counts.get('demo', '').isdigit(), log
    assert counts.get('demo') == '0', (work / 'demo.txt').read_text()[:2000]
    assert 'recorder rows in' in log
    assert re.search(r'bag demo_bag: [1-9][0-9]* messages', log), log


def test_twelve_participants_discover_each_other_without_a_packet_off_loopback(namespace_run):
    work, result, counts, attempt = namespace_run
    names = {f'p{i}' for i in range(PARTICIPANTS)}
    for a in range(attempt + 1):
        # Every attempt: no packet off loopback, and every participant heard all.
        assert counts.get(f'roll{a}') == '0', (work / f'roll{a}.txt').read_text()[:2000]
        for i in range(PARTICIPANTS):
            report = json.loads((work / f'roll{a}_{i}.json').read_text())
            assert set(report['heard']) == names, report
    if attempt:
        stuck = stuck_deleting_the_participant(work, 0)
        warnings.warn(f'roll call run twice: {", ".join(stuck)} stuck deleting the Fast '
                      f'DDS participant the first time (docs/middleware.md: "Fast DDS\'s '
                      f'deadlock at participant deletion")')
        assert int(counts.get('control1', '0')) >= 1, 'the second capture saw nothing'
    statuses = roll_statuses(work, attempt)
    failed = {name: status for name, status in statuses.items() if status != '0'}
    errors = ''.join(f'--- {name} (exit {status}) stderr:\n'
                     f'{(work / f"roll{attempt}_{name[1:]}.err").read_text()[-4000:]}\n'
                     for name, status in failed.items())
    assert not failed, f'exit statuses (124: past its deadline): {statuses}\n{errors}'


def test_the_capture_counts_a_packet_sent_to_the_lan_on_purpose(namespace_run):
    work, result, counts, _ = namespace_run
    assert int(counts.get('control', '0')) >= 1, result.stderr
