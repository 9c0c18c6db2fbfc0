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
The ``vision`` node graph: the paper's graph with physics and a camera per arm.

:func:`vision_graph` is :func:`katana_sm.graphs.paper_graph` with
``config/vision.yaml`` applied after ``config/paper.yaml`` (pybullet arms that
film themselves), each arm's camera topics moved into its namespace
(``/dsm/camera/image_raw`` ...), and one ``tracker`` per arm, which publishes
that arm's ``hand_position``: what the controllers see. The simulator's true
hand goes to ``<arm>/true_hand_position`` and only the recorder reads it, so
errors are true distances, as in the harness, also when the camera cannot see
the hand (its marker hidden in the ball it has reached).
"""

import dataclasses

from katana_sm.graphs import ARMS, config_file, paper_graph
from katana_sm.ros.launcher import NodeSpec

#: The camera topics an arm_sim publishes and a tracker reads.
CAMERA_TOPICS = ('/camera/image_raw', '/camera/depth/image_raw', '/camera/camera_info')


def camera_remaps(namespace):
    """Return the remaps that move the camera topics into ``namespace``."""
    return tuple((topic, namespace.rstrip('/') + topic) for topic in CAMERA_TOPICS)


def vision_graph(params_files=(), csv_path=None, seed=None):
    """
    Return the node specs of the vision graph.

    :param params_files: parameter files applied after ``paper.yaml`` and ``vision.yaml``.
    :param csv_path: where the recorder writes its rows.
    :param seed: seed of babbling, reaching task and RL.
    """
    files = (config_file('vision'),) + tuple(params_files)
    specs = []
    truth = tuple((ns + '/hand_position', ns + '/true_hand_position') for ns, _ in ARMS)
    for spec in paper_graph(files, csv_path, seed):
        if spec.module == 'katana_sm.nodes.arm_sim':
            spec = dataclasses.replace(spec, remaps=spec.remaps + camera_remaps(spec.namespace)
                                       + (('hand_position', 'true_hand_position'),))
        elif spec.module == 'katana_sm.nodes.metrics_recorder':
            spec = dataclasses.replace(spec, remaps=spec.remaps + truth)
        specs.append(spec)
    all_files = (config_file('paper'),) + files
    for namespace, _ in ARMS:
        specs.append(NodeSpec('katana_sm.nodes.tracker', namespace=namespace,
                              params_files=all_files, remaps=camera_remaps(namespace)))
    return specs
