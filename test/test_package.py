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

"""The package is a valid ament_python package and every executable it declares exists."""

import ast
import importlib
import os
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def console_scripts():
    tree = ast.parse(open(os.path.join(ROOT, 'setup.py'), encoding='utf-8').read())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == \
                'console_scripts':
            return [ast.literal_eval(e) for e in node.value.elts]
    raise AssertionError('setup.py defines no console_scripts list')


def test_package_xml_is_format_3_with_the_runtime_dependencies():
    root = ET.parse(os.path.join(ROOT, 'package.xml')).getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == 'katana_sm'
    assert root.find('export/build_type').text == 'ament_python'
    deps = {e.text for e in root.findall('exec_depend')}
    for dep in ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'diagnostic_msgs',
                'python3-numpy', 'python3-scipy', 'python3-matplotlib'):
        assert dep in deps, dep


def test_the_ament_marker_and_setup_cfg_script_dir_exist():
    assert os.path.isfile(os.path.join(ROOT, 'resource', 'katana_sm'))
    cfg = open(os.path.join(ROOT, 'setup.cfg'), encoding='utf-8').read()
    assert 'script_dir=$base/lib/katana_sm' in cfg
    assert 'install_scripts=$base/lib/katana_sm' in cfg


def test_every_console_script_points_at_a_callable():
    for entry in console_scripts():
        name, target = (s.strip() for s in entry.split('='))
        module, func = target.split(':')
        assert callable(getattr(importlib.import_module(module), func)), name
