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

import pytest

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


def _setup_constant(name):
    tree = ast.parse(open(os.path.join(ROOT, 'setup.py'), encoding='utf-8').read())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == name:
            return ast.literal_eval(node.value)
    raise AssertionError(f'setup.py defines no {name}')


def test_the_ros_extra_pins_jazzys_wheels_where_they_exist():
    from packaging.markers import Marker
    wheels = _setup_constant('ROS_WHEELS')
    assert wheels == ('ros-jazzy-rclpy==7.1.6', 'ros-jazzy-common-interfaces==5.3.6',
                      'ros-jazzy-rmw-fastrtps-cpp==8.4.3')
    marker = Marker(_setup_constant('ROS_WHEELS_MARKER'))
    linux = {'platform_system': 'Linux', 'platform_machine': 'x86_64',
             'platform_python_implementation': 'CPython'}
    for version, wanted in (('3.9', False), ('3.10', True), ('3.11', True), ('3.13', True),
                            ('3.14', False)):
        assert marker.evaluate(dict(linux, python_version=version)) is wanted, version
    for where in ({'platform_system': 'Darwin', 'platform_machine': 'arm64'},
                  {'platform_system': 'Windows', 'platform_machine': 'AMD64'},
                  {'platform_machine': 'aarch64'}):
        assert not marker.evaluate(dict(linux, python_version='3.11', **where)), where
    # colcon users get rclpy and the messages from their ROS installation.
    deps = {e.text for e in ET.parse(os.path.join(ROOT, 'package.xml')).getroot()
            .findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'trajectory_msgs'} <= deps


def test_the_config_dir_is_found_with_ament_index_installed_and_no_workspace_sourced(
        monkeypatch):
    from katana_sm import graphs
    pytest.importorskip('ament_index_python', reason='ament_index_python is not installed')
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert os.path.isfile(os.path.join(graphs.config_dir(), 'paper.yaml'))
