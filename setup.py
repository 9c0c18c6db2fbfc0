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

from glob import glob

from setuptools import find_packages, setup

package_name = 'katana_sm'

# Console scripts: `ros2 run katana_sm <name>` finds them under lib/katana_sm.
# Only executables that exist are listed here; a test checks each one imports. Every
# strategy of katana_sm.core.strategies has its controller here, the one node module
# run for that strategy (setup.py runs where numpy may not be, so it cannot read the
# list itself; a test checks that the two agree).
console_scripts = [
    'katana-sm = katana_sm.cli:main',
    'arm_sim = katana_sm.nodes.arm_sim:main',
    'babbling = katana_sm.nodes.babbling:main',
    'as_controller = katana_sm.nodes.controller:as_controller',
    'dsm_controller = katana_sm.nodes.controller:dsm_controller',
    'rl_controller = katana_sm.nodes.controller:rl_controller',
    'combined_controller = katana_sm.nodes.controller:combined_controller',
    'reaching_task = katana_sm.nodes.reaching_task:main',
    'metrics_recorder = katana_sm.nodes.metrics_recorder:main',
    'tracker = katana_sm.nodes.tracker:main',
]

#: The ROS 2 Jazzy wheels on PyPI, pinned (rclpy 7.1.6 is rcl 9.2.8, Fast DDS 2.14).
ROS_WHEELS = ('ros-jazzy-rclpy==7.1.6', 'ros-jazzy-common-interfaces==5.3.6',
              'ros-jazzy-rmw-fastrtps-cpp==8.4.3')
#: Where those wheels exist (environment markers, PEP 508).
ROS_WHEELS_MARKER = ('platform_system == "Linux" and platform_machine == "x86_64" and '
                     'platform_python_implementation == "CPython" and '
                     'python_version >= "3.10" and python_version < "3.14"')

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'katana_sm/ros/fastdds_localhost.xml']),
        ('share/' + package_name + '/config',
         glob('config/*.yaml') + glob('config/*.rviz') + glob('config/*.json')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/urdf', glob('katana_sm/sim/urdf/*.urdf')),
    ],
    package_data={'katana_sm.sim': ['urdf/*.urdf'], 'katana_sm.ros': ['*.xml']},
    install_requires=[
        'setuptools',
        'numpy>=1.24',
        'scipy>=1.10',
        'matplotlib>=3.6',
        'pyyaml>=6',
        'tqdm>=4.60',
        # Bags are read (analyze) and written (record) with these: pure Python, anywhere.
        'rosbags>=0.11',  # its MCAP writer and its reader of a lone .db3 file
        'mcap>=1.1',
    ],
    extras_require={
        # cyclonedds: the independent Cyclone DDS peer of the interoperation tests only;
        # yourdfpy: a URDF parser not ours, for the robot_description tests (pure Python).
        'test': ['pytest>=7', 'pytest-timeout>=2', 'pytest-xdist>=3', 'flake8>=6',
                 'flake8-quotes>=3', 'flake8-import-order>=0.18', 'flake8-builtins>=2',
                 'flake8-comprehensions>=3', 'pydocstyle>=6', 'cyclonedds>=11.0',
                 'yourdfpy>=0.0.56'],
        'sim': ['pybullet>=3.2.5', 'opencv-python-headless>=4.8'],
        # Sweeps on a cluster (katana-sm sweep --executor dask); tested 2025.1 and 2026.11.
        'sweep': ['dask[distributed]>=2025.1,<2027'],
        # ROS 2 Jazzy's own client library, messages and default middleware, as PyPI
        # carries them: CPython 3.10-3.13 on Linux x86_64 only. Elsewhere the markers
        # leave them out: the node graph then needs a ROS 2 Jazzy install or RoboStack,
        # and everything else (reproduce, sweep, ablate, analyze) runs without it.
        'ros': [f'{wheel}; {ROS_WHEELS_MARKER}' for wheel in ROS_WHEELS],
    },
    zip_safe=True,
    maintainer='katana_sm developers',
    maintainer_email='katana-sm@example.org',
    description='Sensorimotor strategies for reaching and tool use on a Katana arm.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': console_scripts,
    },
)
