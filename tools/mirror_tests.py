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
Move test/ into the package's layout: ``test/core/test_dsm.py`` tests ``core/dsm.py``.

Prints the ``git mv`` commands of :data:`MOVES` (``--apply`` runs them) and the files
of :data:`SPLITS`, which one move cannot mirror: they test several modules and are
moved whole to the first name given, then split by hand (test by test, the names are
their prefixes). Unit tests mirror ``katana_sm/``; the tests of a whole graph go to
``test/integration``; the tests of the package as a whole (lint, layers, docs, launch
files, profiles) stay at the top, and so do the helpers several folders share
(``cyclone_peer.py``, ``vision_nodes_support.py``). What the move needed besides (done
with it): ``test/conftest.py`` marks ``test/integration`` ``rclpy`` as it does
``test/nodes``; the node fixtures moved from ``test/nodes/conftest.py`` into
``test/nodes/node_fixtures.py``, which the conftests of both folders import; the helper
imports (``from nodes_support ...``, ``from bag_support ...``) find the helpers' folders
through the ``pythonpath`` line of setup.cfg's ``[tool:pytest]`` (pytest's default import
mode puts only each test file's own folder on ``sys.path``); and, as the folders have no
``__init__.py``, no two test files may share a basename (checked below).

    .venv/bin/python tools/mirror_tests.py            # print
    .venv/bin/python tools/mirror_tests.py --apply    # git mv
"""

import argparse
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MOVES = {
    # core/
    'test/test_babbling.py': 'test/core/test_babbling.py',
    'test/test_checkpoint.py': 'test/core/test_checkpoint.py',
    'test/test_config.py': 'test/core/test_config.py',
    'test/test_controller.py': 'test/core/test_controller.py',
    'test/test_driver.py': 'test/core/test_driver.py',
    'test/test_joints.py': 'test/core/test_joints.py',
    'test/test_jtc.py': 'test/core/test_jtc.py',
    'test/test_katana.py': 'test/core/test_katana.py',
    'test/test_katana_published_chain.py': 'test/core/test_katana_published_chain.py',
    'test/test_katana_stack.py': 'test/core/test_katana_stack.py',
    'test/test_reaching.py': 'test/core/test_reaching.py',
    'test/test_recorder.py': 'test/core/test_recorder.py',
    'test/test_saw.py': 'test/core/test_saw.py',
    'test/test_selection.py': 'test/core/test_selection.py',
    'test/test_strategies.py': 'test/core/test_strategies.py',
    'test/test_workspace.py': 'test/core/test_workspace.py',
    'test/test_combined.py': 'test/core/test_combined.py',
    'test/test_view.py': 'test/core/test_view.py',
    # experiments/
    'test/test_analyze.py': 'test/experiments/test_analyze.py',
    'test/test_katana_experiment.py': 'test/experiments/test_katana_experiment.py',
    'test/test_sweep.py': 'test/experiments/test_sweep.py',
    'test/test_sweep_dask.py': 'test/experiments/test_sweep_dask.py',
    'test/test_toy.py': 'test/experiments/test_toy.py',
    'test/test_vision_loop.py': 'test/experiments/test_vision_loop.py',
    # ros/
    'test/test_bag_record.py': 'test/ros/test_bag.py',
    # a helper, not a test: its importers then say 'from bag_support import'
    'test/test_bag_support.py': 'test/ros/bag_support.py',
    # sim/ and vision/
    'test/test_pybullet_arm.py': 'test/sim/test_arms.py',
    'test/test_sim_camera.py': 'test/sim/test_camera.py',
    'test/test_sim_description.py': 'test/sim/test_description.py',
    'test/test_sim_world.py': 'test/sim/test_world.py',
    'test/test_vision_geometry.py': 'test/vision/test_geometry.py',
    'test/test_vision_image.py': 'test/vision/test_image.py',
    'test/test_vision_tracker.py': 'test/vision/test_tracker.py',
    # nodes/: one node's process; whole graphs are integration tests
    'test/test_tracker_node.py': 'test/nodes/test_tracker_node.py',
    'test/test_bag_graph.py': 'test/integration/test_bag_graph.py',
    'test/nodes/test_graph_best.py': 'test/integration/test_graph_best.py',
    'test/nodes/test_graph_learning.py': 'test/integration/test_graph_learning.py',
    'test/nodes/test_graph_realtime.py': 'test/integration/test_graph_realtime.py',
    'test/nodes/test_mixed_middleware.py': 'test/integration/test_mixed_middleware.py',
    'test/nodes/test_stack_emulation.py': 'test/integration/test_stack_emulation.py',
}

#: Files that test several modules: moved whole to the first name, then split by hand.
SPLITS = {
    'test/test_models.py': {
        'test/core/test_models.py': 'test_build_model_* (the registry) and the helpers',
        'test/core/test_absolute.py': 'test_as_*',
        'test/core/test_dsm.py': 'test_dsm_*',
        'test/core/test_nearest_inverse.py': 'test_nearest_inverse_*',
        'test/core/test_reinforcement.py': 'test_rl_*',
    },
    'test/test_reaching.py': {
        'test/core/test_reaching.py': 'the batched policies and runs (most of it)',
        'test/core/test_oracle.py': 'test_oracle_*',
        'test/core/test_metrics.py': 'the error statistics and the recovery',
    },
    'test/test_katana.py': {
        'test/core/test_katana.py': 'the kinematics',
        'test/core/test_defaults.py': "ArmConfig's tests",
    },
}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--apply', action='store_true', help='run the git mv commands')
    args = parser.parse_args(argv)
    first = {old: next(iter(parts)) for old, parts in SPLITS.items()}
    moves = dict(MOVES)
    moves.update({old: new for old, new in first.items() if old not in MOVES})
    names = {}
    for new in moves.values():
        names.setdefault(os.path.basename(new), []).append(new)
    twice = {name: paths for name, paths in names.items() if len(paths) > 1}
    if twice:
        print(f'two files of one basename (pytest cannot import both): {twice}')
        return 2
    missing = [old for old in moves if not os.path.exists(os.path.join(ROOT, old))]
    if missing:
        print(f'not found (moved already, or renamed since): {", ".join(missing)}')
    for old, new in moves.items():
        if old in missing:
            continue
        command = ['git', 'mv', old, new]
        print(' '.join(command))
        if args.apply:
            os.makedirs(os.path.join(ROOT, os.path.dirname(new)), exist_ok=True)
            subprocess.run(command, cwd=ROOT, check=True)
    print('\nthen split by hand:')
    for old, parts in SPLITS.items():
        for new, what in parts.items():
            print(f'  {old} -> {new}: {what}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
