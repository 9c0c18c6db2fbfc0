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

"""The core knows nothing of the world outside: no middleware, simulator, vision or plots."""

import ast
import os
import subprocess
import sys

CORE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                    'katana_sm', 'core')
FORBIDDEN = {'rclpy', 'cyclonedds', 'pybullet', 'pybullet_utils', 'cv2', 'matplotlib',
             'rosbags'}


def test_no_core_module_imports_a_forbidden_package():
    offenders = []
    for name in sorted(os.listdir(CORE)):
        if not name.endswith('.py'):
            continue
        tree = ast.parse(open(os.path.join(CORE, name), encoding='utf-8').read())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                roots = [a.name.split('.')[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                roots = [node.module.split('.')[0]]
            else:
                continue
            offenders += [f'{name}: {r}' for r in roots if r in FORBIDDEN]
    assert offenders == []


def test_importing_every_core_module_loads_no_forbidden_package():
    modules = [n[:-3] for n in os.listdir(CORE) if n.endswith('.py') and n != '__init__.py']
    code = ('import sys\n'
            + ''.join(f'import katana_sm.core.{m}\n' for m in modules)
            + f'print(sorted(set(m.split(".")[0] for m in sys.modules) & {FORBIDDEN!r}))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == '[]'
