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
(a shortened protocol) runs on the default middleware, then while a graph of 12
participants holds a roll call: there must be none, and the roll call must be
complete. A packet sent there on purpose afterwards must be counted, so a capture
that sees nothing cannot pass for one that saw no traffic. Both ends of the veth pair
are in the namespace: nothing sent there can reach another machine either way.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap

from katana_sm.ros import dds_config
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROLL_CALL = os.path.join(ROOT, 'test', 'ros', 'roll_call.py')
PARTICIPANTS = 12
#: Deadlines: the demo takes about 15 s here, a roll call 3 s (a participant gives up
#: listening at 60 s and prints what it heard).
DEMO_DEADLINE_S = 240
ROLL_DEADLINE_S = 90
SHORT_DEMO = """
/reaching_task:
  ros__parameters:
    steps: 200
    eval: {every: 100, iterations: 100, stops: 4}
    tool: {at_step: 100}
"""

pytestmark = pytest.mark.timeout(600)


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


@pytest.fixture(scope='module')
def namespace_run(tmp_path_factory):
    """Run the demo graph, the roll call and the control packet in a private namespace."""
    reason = _missing()
    if reason:
        pytest.skip(reason)
    work = tmp_path_factory.mktemp('netns')
    (work / 'short.yaml').write_text(SHORT_DEMO)
    python = sys.executable
    # Each process has a deadline of its own (``timeout``, whose status 124 the tests
    # report by name), so one that never exits fails its test instead of hanging them.
    roll_call = 'pids=""\n' + ''.join(
        f'(timeout -k 5 {ROLL_DEADLINE_S} {python} {ROLL_CALL} p{i} {PARTICIPANTS} 60 '
        f'> roll{i}.json; echo $? > roll{i}.rc) & pids="$pids $!"\n'
        for i in range(PARTICIPANTS))
    script = '\n'.join([
        'set -e',
        'ip link set lo up',
        'ip link add lan0 type veth peer name lan1',
        'ip addr add 10.200.0.1/24 dev lan0',
        'ip link set lan0 up', 'ip link set lan1 up',
        'ip route add 224.0.0.0/4 dev lan0',
        _capture('demo'),
        f'timeout -k 10 {DEMO_DEADLINE_S} {python} -m katana_sm.cli launch demo '
        '--params short.yaml --out graph > demo.log 2>&1 || echo "demo_exit $?" >> counts.txt',
        _count('demo'),
        _capture('roll'),
        roll_call, 'wait $pids || true',
        _count('roll'),
        _capture('control'),
        f'{python} -c "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); '
        "s.sendto(b'x', ('239.255.0.1', 7400))\"",
        _count('control'),
    ])
    # The user's environment, without anything that would keep DDS on loopback for us:
    # the project must do that itself.
    ours = {dds_config.RANGE_ENV, *dds_config.loopback_variables()}
    env = {k: v for k, v in os.environ.items() if k not in ours}
    env.update(PYTHONPATH=ROOT, ROS_DOMAIN_ID='0', PYTHONUNBUFFERED='1')
    result = subprocess.run(['unshare', '-n', 'sh', '-c', script], cwd=work, env=env,
                            capture_output=True, text=True, timeout=540)
    counts = {}
    if (work / 'counts.txt').exists():
        for line in (work / 'counts.txt').read_text().splitlines():
            key, _, value = line.partition(' ')
            counts[key] = value
    return work, result, counts


def test_the_demo_graph_sends_no_packet_off_loopback(namespace_run):
    work, result, counts = namespace_run
    assert result.returncode == 0, result.stderr
    log = (work / 'demo.log').read_text()
    assert 'demo_exit' not in counts, \
        f'exit status {counts.get("demo_exit")} (124: past its deadline)\n{log}'
    assert counts.get('demo', '').isdigit(), log
    assert counts.get('demo') == '0', (work / 'demo.txt').read_text()[:2000]
    assert 'recorder rows in' in (work / 'demo.log').read_text()


def test_twelve_participants_discover_each_other_without_a_packet_off_loopback(namespace_run):
    work, result, counts = namespace_run
    assert counts.get('roll') == '0', (work / 'roll.txt').read_text()[:2000]
    names = {f'p{i}' for i in range(PARTICIPANTS)}
    statuses = {f'p{i}': (work / f'roll{i}.rc').read_text().strip()
                for i in range(PARTICIPANTS)}
    assert set(statuses.values()) == {'0'}, f'exit statuses (124: past its deadline): {statuses}'
    for i in range(PARTICIPANTS):
        report = json.loads((work / f'roll{i}.json').read_text())
        assert set(report['heard']) == names, report


def test_the_capture_counts_a_packet_sent_to_the_lan_on_purpose(namespace_run):
    work, result, counts = namespace_run
    assert int(counts.get('control', '0')) >= 1, result.stderr
