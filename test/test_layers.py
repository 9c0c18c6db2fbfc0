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

"""Layers point down: no node loads the harness, analysis loads no node, a controller is light."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NODES = sorted(n[:-3] for n in os.listdir(os.path.join(ROOT, 'katana_sm', 'nodes'))
               if n.endswith('.py') and not n.startswith('_'))
CONTROLLERS = ('as_controller', 'dsm_controller', 'rl_controller')


def loaded_after(statements, prefixes):
    """Return the modules starting with one of ``prefixes`` loaded by ``statements``."""
    code = ('import sys\n' + statements + '\n'
            f'print(sorted(m for m in sys.modules if m.startswith({tuple(prefixes)!r})))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    return eval(out.stdout.strip())  # a list of module names printed by the child


def test_no_node_loads_the_experiment_harness():
    for node in NODES:
        assert loaded_after(f'import katana_sm.nodes.{node}', ['katana_sm.experiments']) == [], \
            node


def test_the_bag_analysis_loads_no_node_module():
    loaded = loaded_after('import katana_sm.experiments.analyze', ['katana_sm.nodes'])
    # The message edge (conversions shared by nodes and analysis) is not a node.
    assert loaded in ([], ['katana_sm.nodes', 'katana_sm.nodes._edge']), loaded


def test_a_controller_and_what_it_builds_load_neither_scipy_nor_matplotlib():
    for node in CONTROLLERS:
        statements = (f'import katana_sm.nodes.{node}\n'
                      'from katana_sm.core.defaults import MODEL_DEFAULTS\n'
                      'from katana_sm.core.katana import katana_space\n'
                      'from katana_sm.core.models import build_model\n'
                      'import numpy as np\n'
                      'for name, config in MODEL_DEFAULTS.items():\n'
                      '    build_model(name, katana_space(), config(),'
                      ' rng=np.random.default_rng(0))\n')
        assert loaded_after(statements, ['scipy', 'matplotlib']) == [], node


def test_the_harness_takes_its_defaults_from_core():
    from katana_sm.core import defaults, protocol
    from katana_sm.experiments.katana import KatanaExperimentConfig

    config = KatanaExperimentConfig()
    assert config.as_ == defaults.default_as_config()
    assert config.dsm == defaults.default_dsm_config()
    assert config.rl == defaults.default_rl_config()
    assert config.arm == defaults.ArmConfig()
    conductor = protocol.ProtocolConfig()
    for key in ('seed', 'steps', 'arm', 'babble', 'tool', 'eval'):
        assert getattr(conductor, key) == getattr(config, key), key
