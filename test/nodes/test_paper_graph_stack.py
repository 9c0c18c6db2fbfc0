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
The paper's graph rehearsed against three emulated Katana stacks.

``katana-sm launch paper --params config/katana_stack.yaml`` as a lab would start
it before it touches the arm, with a protocol compressed to 49 babbling steps and two
evaluations of 14 iterations (77 periods, 11 s at the stacks' 7 Hz): every arm_sim
is the stack (seven joints, 7 Hz, its JointTrajectoryController), every controller
drives it over the five arm joints, and every arm accepts every trajectory.
"""

from katana_sm.core.katana_stack import ARM_CONTROLLER_JOINTS
from katana_sm.core.strategies import names, STRATEGIES
from nodes_support import diagnostics
import pytest
from test_hardware_graph import STACK_YAML

pytestmark = pytest.mark.timeout(300)

STEPS, ITERATIONS = 49, 14
SHORT_YAML = f"""
/reaching_task:
  ros__parameters:
    steps: {STEPS}
    eval:
      every: {STEPS}
      iterations: {ITERATIONS}
      stops: 2
    tool:
      at_step: 100000
"""


def listen_to_the_stacks(out):
    """Return a meddler that records every arm's diagnostics and trajectories meanwhile."""
    def meddle(nodes, done):
        from node_harness import Probe
        probe = Probe('stack_listener')
        try:
            for strategy in STRATEGIES:
                ns = strategy.namespace.rstrip('/')
                out[ns] = {
                    'diags': probe.listen('diagnostic_msgs/msg/DiagnosticArray',
                                          ns + '/diagnostics'),
                    'sent': probe.listen('trajectory_msgs/msg/JointTrajectory',
                                         ns + '/arm_controller/joint_trajectory',
                                         depth=1000),
                    'states': probe.listen('sensor_msgs/msg/JointState', ns + '/joint_states',
                                           depth=1000)}
            probe.spin_until(done.is_set, 280.0)
        finally:
            probe.close()
    return meddle


@pytest.fixture(scope='module')
def rehearsal(tmp_path_factory, loopback_node_domain):
    from test_graph_learning import run_paper_graph
    with open(STACK_YAML) as stream:
        stack = stream.read()
    heard = {}
    run = run_paper_graph(tmp_path_factory.mktemp('paper_stack'),
                          {'katana_stack.yaml': stack, 'short.yaml': SHORT_YAML},
                          timeout_s=240.0, meddle=listen_to_the_stacks(heard))
    run['heard'] = heard
    return run


def test_the_paper_graph_runs_against_the_stacks_and_every_trajectory_is_accepted(
        rehearsal):
    assert rehearsal['code'] == 0, rehearsal['logs']['reaching_task']
    rows = rehearsal['rows']
    assert sorted((int(r['step']), r['model']) for r in rows) == sorted(
        (step, model) for step in (0, STEPS) for model in names())
    periods = STEPS + 2 * ITERATIONS
    for ns, heard in sorted(rehearsal['heard'].items()):
        said = [diagnostics(m)['arm_sim'] for _, m in heard['diags']
                if 'arm_sim' in diagnostics(m)]
        assert said, rehearsal['logs'][f'{ns[1:]}/arm_sim']
        accepted = int(said[-1]['trajectories_accepted'])
        refused = int(said[-1]['trajectories_refused'])
        print(f'{ns}: {accepted} trajectories accepted, {refused} refused '
              f'({periods} periods)')
        assert refused == 0, said[-1]
        assert accepted >= 0.6 * periods, (ns, said[-1])
        assert {tuple(m.joint_names) for _, m in heard['sent']} == {
            tuple(ARM_CONTROLLER_JOINTS)}
        assert all(len(m.name) == 7 for _, m in heard['states'])
        assert float(said[-1]['beyond_limits_rad']) <= 0.0, said[-1]
    for row in rows:
        assert row['missing'] == '0' and row['mean_m'] != '', row
